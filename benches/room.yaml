# the furnished room of the context -> command and executor benches (odom, m)
obstacles:
  - {name: back wall, box: {center: [-1.2, 0.0], size: [0.1, 5.0], z: [0.0, 2.5]}}
  - {name: left wall, box: {center: [0.5, 1.6], size: [5.0, 0.1], z: [0.0, 2.5]}}
  - {name: right wall, box: {center: [0.5, -1.6], size: [5.0, 0.1], z: [0.0, 2.5]}}
  - {name: cabinet, box: {center: [0.4, 1.1], size: [0.6, 0.4], z: [0.0, 1.2]}}
  - {name: bin, cylinder: {center: [-0.3, -0.9], radius: 0.15, z: [0.0, 0.5]}}
  - {name: chair leg 1, cylinder: {center: [1.5, -0.6], radius: 0.02, z: [0.0, 0.45]}}
  - {name: chair leg 2, cylinder: {center: [1.9, -0.6], radius: 0.02, z: [0.0, 0.45]}}
