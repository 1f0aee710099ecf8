//! ANSI/IES LM-63 photometric files.
//!
//! [`parse`] reads every LM-63 version in use (1986, 1991, 1995, 2002, 2019) from raw bytes
//! (IES files are often Latin-1, so the reader never asks for UTF-8). The result is an
//! [`IesProfile`]: the header (keywords, tilt, lamp data) and a validated candela grid, with
//! the photometric facts UsdLux rules need: [`IesProfile::peak`], [`IesProfile::aim`],
//! [`IesProfile::beam_angle`] and [`IesProfile::power`]. [`IesCache`] reads each file once
//! per run, however many lights share it.
//!
//! Numbers are read and kept as f64: the files carry at most 7-8 significant digits, but
//! the power is a sum over up to millions of samples and its quadrature error is measured
//! down to 1e-15 (see `docs/ies.md`), far below what f32 could resolve.

mod cache;
mod parse;
mod photometry;
mod scan;

use std::path::PathBuf;

pub use cache::{IesCache, load_profile};
pub use parse::{parse, parse_with_loader};
pub use photometry::{Aim, AimFacts, Peak, PowerEstimate, PowerMethod};

/// A file that is not a valid LM-63 file: where, and what was expected there.
///
/// `line` and `column` are one-based; the column counts bytes (IES files are byte oriented
/// and often Latin-1). `line == 0` means the error is about the file as a whole (it could
/// not be read).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct IesError {
    pub line: u32,
    pub column: u32,
    pub message: String,
}

impl std::fmt::Display for IesError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.line == 0 {
            f.write_str(&self.message)
        } else {
            write!(f, "{}:{}: {}", self.line, self.column, self.message)
        }
    }
}

impl std::error::Error for IesError {}

/// Which revision of LM-63 a file follows, from its first line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Version {
    /// No format line: the file starts with free text.
    Lm63_1986,
    /// `IESNA91`
    Lm63_1991,
    /// `IESNA:LM-63-1995`
    Lm63_1995,
    /// `IESNA:LM-63-2002`
    Lm63_2002,
    /// `IES:LM-63-2019`
    Lm63_2019,
}

impl Version {
    /// Keywords the revision requires in the header.
    pub fn required_keywords(self) -> &'static [&'static str] {
        match self {
            Version::Lm63_1986 => &[],
            Version::Lm63_1991 | Version::Lm63_1995 | Version::Lm63_2002 => &["TEST", "MANUFAC"],
            Version::Lm63_2019 => &["TEST", "TESTLAB", "ISSUEDATE", "MANUFAC"],
        }
    }
}

/// One `[NAME] value` header line, with its `[MORE]` continuations joined by `\n`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Keyword {
    /// The name between the brackets, as written.
    pub name: String,
    pub value: String,
    /// The line the keyword starts on.
    pub line: u32,
}

/// The lamp-to-luminaire geometry and the multiplying factors for tilted lamps.
#[derive(Clone, Debug, PartialEq)]
pub struct TiltData {
    /// 1: vertical base-up or base-down, 2: horizontal, stays horizontal when tilted,
    /// 3: horizontal, tilts in its vertical plane.
    pub lamp_to_luminaire_geometry: u8,
    /// Tilt angles in degrees, increasing.
    pub angles: Vec<f64>,
    /// One multiplying factor per angle.
    pub factors: Vec<f64>,
}

/// What happened to an external tilt file (`TILT=<file>`).
#[derive(Clone, Debug, PartialEq)]
pub enum TiltLoad {
    /// No loader was given, so the file was only recorded.
    NotAttempted,
    Loaded(TiltData),
    /// The file could not be read or parsed; the error's line refers to the tilt file.
    Failed(IesError),
}

/// The `TILT=` line and what it refers to.
#[derive(Clone, Debug, PartialEq)]
pub enum Tilt {
    /// `TILT=NONE`: output does not depend on tilt.
    None,
    /// `TILT=INCLUDE`: the block follows the tilt line.
    Included(TiltData),
    /// `TILT=<file>`.
    External {
        /// The name as written after `TILT=`.
        file: String,
        /// The path it resolves to, relative to the IES file (when the file's path is known).
        resolved: Option<PathBuf>,
        load: TiltLoad,
    },
}

/// Lumens per lamp, where -1 means absolute photometry (common for LED luminaires).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LampLumens {
    Absolute,
    Rated(f64),
}

/// The goniometric coordinate system of the candela grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PhotometricType {
    /// Type C (1): vertical polar axis; vertical angle 0 is nadir, 180 zenith.
    C,
    /// Type B (2): planes share a horizontal axis; (0, 0) is nadir. Floodlights.
    B,
    /// Type A (3): vertical planes, vertical angle is elevation (-90 is nadir). Automotive.
    A,
}

/// Units of the luminous opening dimensions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Units {
    Feet,
    Meters,
}

/// How the horizontal angles cover the full circle of azimuths.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum HorizontalSymmetry {
    /// Type C, a single angle: the same in every direction around the polar axis.
    Rotational,
    /// Type C, 0-90: symmetric in each quadrant.
    Quadrant,
    /// Type C, 0-180: symmetric about the 0-180 plane.
    Bilateral,
    /// Type C, 90-270: symmetric about the 90-270 plane.
    Bilateral90To270,
    /// Type C, 0-360: no symmetry.
    None,
    /// Types A and B, 0-90: symmetric about the 0 plane (mirrored to -90..90).
    Lateral,
    /// Types A and B, -90..90: no symmetry.
    Hemisphere,
}

/// The header fields of an LM-63 file (everything but the candela grid).
#[derive(Clone, Debug, PartialEq)]
pub struct IesHeader {
    pub version: Version,
    /// Header lines that are neither keywords nor the tilt line (the whole description in
    /// LM-63-1986 files).
    pub free_text: Vec<String>,
    pub keywords: Vec<Keyword>,
    pub tilt: Tilt,
    pub lamp_count: u32,
    pub lumens_per_lamp: LampLumens,
    pub candela_multiplier: f64,
    pub units: Units,
    /// Width, length and height of the luminous opening (negative values mean round shapes
    /// in LM-63-2002 and later).
    pub width: f64,
    pub length: f64,
    pub height: f64,
    pub ballast_factor: f64,
    /// "Ballast-lamp photometric factor" before LM-63-2019, "file generation type" in 2019.
    pub ballast_lamp_factor_or_file_generation_type: f64,
    pub input_watts: f64,
    /// Where data after the candela block begins, as (line, column); LM-63 allows none.
    pub trailing_data: Option<(u32, u32)>,
}

impl IesHeader {
    /// The first keyword with this name (case-sensitive, without brackets).
    pub fn keyword(&self, name: &str) -> Option<&Keyword> {
        self.keywords.iter().find(|k| k.name == name)
    }

    /// The keywords this file's revision requires that it lacks.
    pub fn missing_required_keywords(&self) -> Vec<&'static str> {
        self.version
            .required_keywords()
            .iter()
            .copied()
            .filter(|name| self.keyword(name).is_none())
            .collect()
    }

    /// The factor between file candela values and absolute candela: the candela
    /// multiplier times the ballast factor, times the ballast-lamp photometric factor in
    /// revisions before 2019 (in 2019 that field is the file generation type, not a factor).
    pub fn candela_scale(&self) -> f64 {
        let lamp_factor = if self.version >= Version::Lm63_2019 {
            1.0
        } else {
            self.ballast_lamp_factor_or_file_generation_type
        };
        self.candela_multiplier * self.ballast_factor * lamp_factor
    }
}

/// A parsed, validated LM-63 profile.
///
/// The grid invariants hold for every value of this type: both angle lists are non-empty,
/// strictly increasing and follow the first/last-angle conventions of the photometric
/// type, and every candela value is finite.
#[derive(Clone, Debug, PartialEq)]
pub struct IesProfile {
    pub header: IesHeader,
    photometric_type: PhotometricType,
    vertical_angles: Vec<f64>,
    horizontal_angles: Vec<f64>,
    /// Absolute candela (file values times [`IesHeader::candela_scale`]), one run of
    /// `vertical_angles.len()` values per horizontal angle.
    candela: Vec<f64>,
}

impl IesProfile {
    pub fn photometric_type(&self) -> PhotometricType {
        self.photometric_type
    }

    /// Vertical angles in degrees, strictly increasing.
    pub fn vertical_angles(&self) -> &[f64] {
        &self.vertical_angles
    }

    /// Horizontal angles in degrees, strictly increasing.
    pub fn horizontal_angles(&self) -> &[f64] {
        &self.horizontal_angles
    }

    /// Absolute candela at a grid point, or `None` outside the grid.
    pub fn candela(&self, horizontal_index: usize, vertical_index: usize) -> Option<f64> {
        let count = self.vertical_angles.len();
        if vertical_index >= count || horizontal_index >= self.horizontal_angles.len() {
            return None;
        }
        self.candela
            .get(horizontal_index * count + vertical_index)
            .copied()
    }

    /// The absolute candela values of one horizontal angle, one per vertical angle.
    pub fn candela_column(&self, horizontal_index: usize) -> &[f64] {
        let count = self.vertical_angles.len();
        let start = (horizontal_index * count).min(self.candela.len());
        let end = (start + count).min(self.candela.len());
        &self.candela[start..end]
    }

    /// How the horizontal angles extend to the full circle.
    pub fn horizontal_symmetry(&self) -> HorizontalSymmetry {
        parse::horizontal_symmetry(self.photometric_type, &self.horizontal_angles)
            .unwrap_or(HorizontalSymmetry::None)
    }

    /// Types A and B with vertical angles 0..90: mirrored to -90..90, as common readers do
    /// (LM-63 allows the range but does not spell out its meaning).
    pub fn vertical_is_mirrored(&self) -> bool {
        self.photometric_type != PhotometricType::C
            && self
                .vertical_angles
                .first()
                .is_some_and(|&first| parse::angle_is(first, 0.0))
    }
}
