//! The DMP file format: human-readable YAML (serde).
//!
//! ```yaml
//! format_version: 1
//! name: handover_baton
//! frame: base_link
//! units: { length: metres, time: seconds, angle: radians }
//! num_basis: 50
//! alpha_x: 4.605170185988091
//! alpha_z: 25.0
//! beta_z: 6.25
//! overlap: 0.5
//! alpha_g: 12.5          # goal filter gain, null = goal jumps
//! alpha_e: 0.0           # phase-stopping gain
//! tau: 1.5               # s, nominal duration
//! y0: [0.0, 0.0, 0.0]    # start (m)
//! g: [0.3, 0.1, 0.2]     # goal (m)
//! weights: { x: [...], y: [...], z: [...] }   # num_basis each, metres
//! orientation:           # optional
//!   q0: { w: 1.0, x: 0.0, y: 0.0, z: 0.0 }
//!   qg: { w: 1.0, x: 0.0, y: 0.0, z: 0.0 }
//!   weights: { x: [...], y: [...], z: [...] } # radians
//! provenance:            # optional
//!   source_bag: bags/kth_handover_demo
//!   topic: /mocap/baton
//!   segment_start: 1.9
//!   segment_end: 3.3
//! ```
//!
//! Loading validates everything (units, counts, NaN/inf, tau > 0, parameter ranges,
//! unit quaternions — normalised when within 1e-3 of unit length, rejected otherwise);
//! unknown fields are rejected so that typos do not pass silently.

use std::path::Path;

use nalgebra::{DMatrix, Quaternion, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use super::cartesian::CartesianDmp;
use super::error::{check_len, DmpError, Result};
use super::params::DmpParams;
use super::position::PositionDmp;
use super::quaternion::QuaternionDmp;

/// Current file format version.
pub const FORMAT_VERSION: u32 = 1;

/// Units of the file (fixed: metres, seconds, radians; checked on load).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Units {
    /// "metres".
    pub length: String,
    /// "seconds".
    pub time: String,
    /// "radians".
    pub angle: String,
}

impl Default for Units {
    fn default() -> Self {
        Self {
            length: "metres".into(),
            time: "seconds".into(),
            angle: "radians".into(),
        }
    }
}

/// Weights per dimension.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DimWeights {
    /// x weights.
    pub x: Vec<f64>,
    /// y weights.
    pub y: Vec<f64>,
    /// z weights.
    pub z: Vec<f64>,
}

impl DimWeights {
    fn from_matrix(w: &DMatrix<f64>) -> Self {
        let row = |r: usize| w.row(r).iter().copied().collect();
        Self {
            x: row(0),
            y: row(1),
            z: row(2),
        }
    }

    fn to_matrix(&self, what: &str, n: usize) -> Result<DMatrix<f64>> {
        check_len(&format!("{what} weights.x"), n, self.x.len())?;
        check_len(&format!("{what} weights.y"), n, self.y.len())?;
        check_len(&format!("{what} weights.z"), n, self.z.len())?;
        let mut m = DMatrix::zeros(3, n);
        for i in 0..n {
            m[(0, i)] = self.x[i];
            m[(1, i)] = self.y[i];
            m[(2, i)] = self.z[i];
        }
        Ok(m)
    }
}

/// A quaternion written out by component names.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuatYaml {
    /// Scalar part.
    pub w: f64,
    /// i.
    pub x: f64,
    /// j.
    pub y: f64,
    /// k.
    pub z: f64,
}

impl QuatYaml {
    fn from_quat(q: &UnitQuaternion<f64>) -> Self {
        Self {
            w: q.w,
            x: q.i,
            y: q.j,
            z: q.k,
        }
    }

    fn to_quat(self, what: &'static str) -> Result<UnitQuaternion<f64>> {
        let q = Quaternion::new(self.w, self.x, self.y, self.z);
        if !q.coords.iter().all(|c| c.is_finite()) {
            return Err(DmpError::NonFinite { what, index: 0 });
        }
        let n = q.norm();
        if (n - 1.0).abs() > 1e-3 {
            return Err(DmpError::InvalidFile(format!(
                "{what} is not a unit quaternion (norm {n})"
            )));
        }
        Ok(UnitQuaternion::new_normalize(q))
    }
}

/// Orientation part of the file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OrientationPart {
    /// Start orientation.
    pub q0: QuatYaml,
    /// Goal orientation.
    pub qg: QuatYaml,
    /// Weights (radians).
    pub weights: DimWeights,
}

/// Where the demonstration came from.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Provenance {
    /// Source rosbag2 directory / file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source_bag: Option<String>,
    /// Topic of the demonstrated motion.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub topic: Option<String>,
    /// Segment start (s, bag time or time since bag start — say which in `notes`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub segment_start: Option<f64>,
    /// Segment end (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub segment_end: Option<f64>,
    /// Free text (preprocessing, filter cut-off, ...).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub notes: Option<String>,
}

/// Descriptive data stored with a DMP.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DmpInfo {
    /// Name of the skill.
    pub name: String,
    /// Frame of positions / orientations (e.g. "base_link", "mocap").
    pub frame: String,
    /// Provenance.
    pub provenance: Option<Provenance>,
}

/// The on-disk representation of a [`CartesianDmp`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DmpFile {
    /// Format version ([`FORMAT_VERSION`]).
    pub format_version: u32,
    /// Name of the skill.
    pub name: String,
    /// Reference frame.
    pub frame: String,
    /// Units (metres, seconds, radians).
    pub units: Units,
    /// Number of basis functions.
    pub num_basis: usize,
    /// Canonical decay.
    pub alpha_x: f64,
    /// Damping.
    pub alpha_z: f64,
    /// Stiffness factor.
    pub beta_z: f64,
    /// Basis overlap.
    pub overlap: f64,
    /// Goal filter gain (null = none).
    #[serde(default)]
    pub alpha_g: Option<f64>,
    /// Phase-stopping gain.
    #[serde(default)]
    pub alpha_e: f64,
    /// Time constant (s).
    pub tau: f64,
    /// Start position (m).
    pub y0: [f64; 3],
    /// Goal position (m).
    pub g: [f64; 3],
    /// Position weights.
    pub weights: DimWeights,
    /// Orientation part.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orientation: Option<OrientationPart>,
    /// Provenance.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provenance: Option<Provenance>,
}

impl DmpFile {
    /// File contents of a DMP.
    pub fn from_dmp(dmp: &CartesianDmp, info: &DmpInfo) -> Self {
        let p = dmp.params();
        let pos = dmp.position();
        Self {
            format_version: FORMAT_VERSION,
            name: info.name.clone(),
            frame: info.frame.clone(),
            units: Units::default(),
            num_basis: p.num_basis,
            alpha_x: p.alpha_x,
            alpha_z: p.alpha_z,
            beta_z: p.beta_z,
            overlap: p.overlap,
            alpha_g: p.alpha_g,
            alpha_e: p.alpha_e,
            tau: pos.tau(),
            y0: pos.start().into(),
            g: pos.goal().into(),
            weights: DimWeights::from_matrix(pos.weights()),
            orientation: dmp.orientation().map(|r| OrientationPart {
                q0: QuatYaml::from_quat(&r.start()),
                qg: QuatYaml::from_quat(&r.goal()),
                weights: DimWeights::from_matrix(r.weights()),
            }),
            provenance: info.provenance.clone(),
        }
    }

    /// Descriptive part.
    pub fn info(&self) -> DmpInfo {
        DmpInfo {
            name: self.name.clone(),
            frame: self.frame.clone(),
            provenance: self.provenance.clone(),
        }
    }

    /// Validates and builds the DMP.
    pub fn to_dmp(&self) -> Result<CartesianDmp> {
        if self.format_version != FORMAT_VERSION {
            return Err(DmpError::InvalidFile(format!(
                "format_version {} is not supported (expected {FORMAT_VERSION})",
                self.format_version
            )));
        }
        let u = &self.units;
        if u.length != "metres" || u.time != "seconds" || u.angle != "radians" {
            return Err(DmpError::InvalidFile(format!(
                "units must be metres / seconds / radians, got {} / {} / {}",
                u.length, u.time, u.angle
            )));
        }
        let params = DmpParams {
            num_basis: self.num_basis,
            alpha_x: self.alpha_x,
            alpha_z: self.alpha_z,
            beta_z: self.beta_z,
            overlap: self.overlap,
            alpha_g: self.alpha_g,
            alpha_e: self.alpha_e,
        };
        params.validate()?;
        let w = self.weights.to_matrix("position", self.num_basis)?;
        let pos = PositionDmp::new(
            params,
            self.tau,
            Vector3::from(self.y0),
            Vector3::from(self.g),
            w,
        )?;
        let rot = match &self.orientation {
            None => None,
            Some(o) => Some(QuaternionDmp::new(
                params,
                self.tau,
                o.q0.to_quat("orientation.q0")?,
                o.qg.to_quat("orientation.qg")?,
                o.weights.to_matrix("orientation", self.num_basis)?,
            )?),
        };
        CartesianDmp::new(pos, rot)
    }

    /// YAML text.
    pub fn to_yaml_string(&self) -> Result<String> {
        Ok(serde_yaml::to_string(self)?)
    }

    /// Parses YAML text (and validates it).
    pub fn from_yaml_str(s: &str) -> Result<Self> {
        let f: DmpFile = serde_yaml::from_str(s)?;
        f.to_dmp()?;
        Ok(f)
    }

    /// Writes the YAML file.
    pub fn save_yaml(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        std::fs::write(path, self.to_yaml_string()?).map_err(|source| DmpError::Io {
            path: path.to_path_buf(),
            source,
        })
    }

    /// Reads and validates a YAML file.
    pub fn load_yaml(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let s = std::fs::read_to_string(path).map_err(|source| DmpError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_yaml_str(&s)
    }
}

impl CartesianDmp {
    /// Saves the DMP with its name, frame and provenance as YAML.
    pub fn save_yaml(&self, path: impl AsRef<Path>, info: &DmpInfo) -> Result<()> {
        DmpFile::from_dmp(self, info).save_yaml(path)
    }

    /// Loads and validates a DMP YAML file.
    pub fn load_yaml(path: impl AsRef<Path>) -> Result<(Self, DmpInfo)> {
        let f = DmpFile::load_yaml(path)?;
        Ok((f.to_dmp()?, f.info()))
    }
}
