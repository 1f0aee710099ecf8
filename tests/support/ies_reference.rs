//! The mpmath power reference (`tools/ies_power_reference.py`), shared by `tests/ies.rs`
//! and `benches/ies_power.rs`.

use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};

use luxlint::ies::{HorizontalSymmetry, IesProfile, PhotometricType};

/// One JSON line describing the profile's grid in its native polar form.
fn grid_json(profile: &IesProfile) -> String {
    let offset = match profile.photometric_type() {
        PhotometricType::C => 0.0,
        PhotometricType::A | PhotometricType::B => 90.0,
    };
    let symmetry = match profile.horizontal_symmetry() {
        HorizontalSymmetry::Rotational => "rotational",
        HorizontalSymmetry::Quadrant => "quadrant",
        HorizontalSymmetry::Bilateral => "bilateral",
        HorizontalSymmetry::Bilateral90To270 => "bilateral_90_270",
        HorizontalSymmetry::None => "none",
        HorizontalSymmetry::Lateral => "lateral",
        HorizontalSymmetry::Hemisphere => "hemisphere",
    };
    let columns: Vec<&[f64]> = (0..profile.horizontal_angles().len())
        .map(|h| profile.candela_column(h))
        .collect();
    let polar: Vec<f64> = profile
        .vertical_angles()
        .iter()
        .map(|v| v + offset)
        .collect();
    serde_json::json!({
        "polar_degrees": polar,
        "azimuth_degrees": profile.horizontal_angles(),
        "columns": columns,
        "symmetry": symmetry,
        "vertical_mirrored": profile.vertical_is_mirrored(),
    })
    .to_string()
}

/// The mpmath power of each profile, or `Err(reason)` when python3 or mpmath is missing.
pub fn mpmath_powers(profiles: &[&IesProfile]) -> Result<Vec<f64>, String> {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/ies_power_reference.py");
    let input: String = profiles.iter().map(|p| grid_json(p) + "\n").collect();
    let mut child = Command::new("python3")
        .arg(&script)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| format!("python3 is not available: {e}"))?;
    child
        .stdin
        .take()
        .ok_or("no stdin for python3")?
        .write_all(input.as_bytes())
        .map_err(|e| format!("cannot write to python3: {e}"))?;
    let output = child
        .wait_with_output()
        .map_err(|e| format!("python3 did not finish: {e}"))?;
    if !output.status.success() {
        return Err(format!(
            "{} failed (is mpmath installed?): {}",
            script.display(),
            String::from_utf8_lossy(&output.stderr).trim()
        ));
    }
    let values: Vec<f64> = String::from_utf8_lossy(&output.stdout)
        .lines()
        .map(|line| line.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|e| format!("unexpected output from {}: {e}", script.display()))?;
    if values.len() != profiles.len() {
        return Err(format!(
            "expected {} values, got {}",
            profiles.len(),
            values.len()
        ));
    }
    Ok(values)
}
