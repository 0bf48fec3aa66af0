<?xml version="1.0"?>
<!-- The hand-over suite on the robot:
       ros2 launch hsr_handover handover.launch.xml [fake_hsr:=true] [use_sim_time:=true] [thread_priority:=50] [perception:=ros4hri]
     with the install prefix on AMENT_PREFIX_PATH (scripts/install.sh PREFIX; see the README).
     Then start a hand-over with `handover execute` or `ros2 action send_goal /handover/execute ...`.
     Each node has its own SROS2 enclave (/hsr_handover/<node>); it is used only with
     ROS_SECURITY_ENABLE=true (README, "Security"). -->
<launch>
  <arg name="fake_hsr" default="false" description="also start the kinematic fake HSR (no robot)"/>
  <arg name="use_sim_time" default="false" description="follow /clock, e.g. ros2 bag play --clock"/>
  <arg name="thread_priority" default="0" description="SCHED_FIFO priority 1-99 of every node's process (0 = normal scheduler; 50 as ros2_control's controller_manager; needs CAP_SYS_NICE or an rtprio limit, else the node warns and runs normally)"/>
  <arg name="perception" default="detections" description="the context estimator's input: detections (vision_msgs boxes), ros4hri (a REP 155 body detector such as hri_fullbody) or both"/>
  <arg name="params_dir" default="$(find-pkg-share hsr_handover)/params" description="the nodes' params files"/>

  <node pkg="hsr_handover" exec="context_estimator" name="context_estimator" output="screen" ros_args="--enclave /hsr_handover/context_estimator">
    <param from="$(var params_dir)/context_estimator.yaml"/>
    <param name="input" value="$(var perception)"/>
    <param name="use_sim_time" value="$(var use_sim_time)"/>
    <param name="thread_priority" value="$(var thread_priority)"/>
  </node>
  <node pkg="hsr_handover" exec="handover_policy" name="handover_policy" output="screen" ros_args="--enclave /hsr_handover/handover_policy">
    <param from="$(var params_dir)/handover_policy.yaml"/>
    <param name="use_sim_time" value="$(var use_sim_time)"/>
    <param name="thread_priority" value="$(var thread_priority)"/>
  </node>
  <node pkg="hsr_handover" exec="dmp_executor" name="dmp_executor" output="screen" ros_args="--enclave /hsr_handover/dmp_executor">
    <param from="$(var params_dir)/dmp_executor.yaml"/>
    <param name="use_sim_time" value="$(var use_sim_time)"/>
    <param name="thread_priority" value="$(var thread_priority)"/>
  </node>
  <node if="$(var fake_hsr)" pkg="hsr_handover" exec="fake_hsr" name="fake_hsr" output="screen" ros_args="--enclave /hsr_handover/fake_hsr">
    <param from="$(var params_dir)/fake_hsr.yaml"/>
    <param name="use_sim_time" value="$(var use_sim_time)"/>
    <param name="thread_priority" value="$(var thread_priority)"/>
  </node>
</launch>
