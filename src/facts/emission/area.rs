//! World-space surface areas (the `normalize` size factor) of light shapes.
//!
//! Everything is f64: authored sizes are f32 and transforms f64, and an area
//! is a product of both. Before multiplying, each transformed axis is split
//! into a power of two and a vector of magnitude in [1, 2) ([`Scaled`]), so a
//! radius of 1e30 under a scale of 1e300, or a determinant of 1e-300, neither
//! overflows nor flushes to zero; the power of two is carried exactly.
//!
//! Transforms are glam column-vector matrices: a local point `p` lands at
//! `world * p`, so the columns of the 3x3 linear part are the images of the
//! local X, Y, Z axes. (USD's row-vector `matrix4d` rows are these columns.)
//! Translation never changes an area and is ignored. Negative sizes count by
//! magnitude: a mirrored light has the same area.

use std::f64::consts::PI;

use glam::{DMat3, DVec3};

use super::elliptic::{agm_with_sum, carlson_rg};
use super::scaled::Scaled;

/// How to compute the perimeter of an ellipse (the cylinder's cross-section).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PerimeterMethod {
    /// Gauss–Kummer via the arithmetic-geometric mean (exact, quadratic convergence).
    Agm,
    /// 8·R_G(0, a², b²) with Carlson's duplication (exact).
    Carlson,
    /// Ramanujan's first approximation π[3(a+b) − √((3a+b)(a+3b))].
    RamanujanI,
    /// Ramanujan's second approximation π(a+b)(1 + 3h/(10 + √(4−3h))).
    RamanujanII,
    /// The Gauss–Kummer series in h = ((a−b)/(a+b))², truncated after `terms` terms.
    GaussKummer { terms: usize },
}

impl PerimeterMethod {
    /// A short name for reports and tables.
    pub fn name(self) -> &'static str {
        match self {
            PerimeterMethod::Agm => "AGM (Gauss-Kummer)",
            PerimeterMethod::Carlson => "Carlson 8 R_G(0,a^2,b^2)",
            PerimeterMethod::RamanujanI => "Ramanujan I",
            PerimeterMethod::RamanujanII => "Ramanujan II",
            PerimeterMethod::GaussKummer { terms: 4 } => "Gauss-Kummer series, 4 terms",
            PerimeterMethod::GaussKummer { terms: 16 } => "Gauss-Kummer series, 16 terms",
            PerimeterMethod::GaussKummer { .. } => "Gauss-Kummer series",
        }
    }
}

/// How to compute the surface area of an ellipsoid (the transformed sphere).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EllipsoidAreaMethod {
    /// 4π·a·b·R_G((c/a)², (c/b)², 1) with Carlson's R_F and R_D (exact).
    Carlson,
    /// Legendre's form with F(φ,k) and E(φ,k) by adaptive Simpson quadrature.
    LegendreQuadrature,
    /// Thomsen's approximation 4π((aᵖbᵖ + aᵖcᵖ + bᵖcᵖ)/3)^(1/p), p = 1.6075.
    Thomsen,
}

impl EllipsoidAreaMethod {
    /// A short name for reports and tables.
    pub fn name(self) -> &'static str {
        match self {
            EllipsoidAreaMethod::Carlson => "Carlson R_G (R_F, R_D)",
            EllipsoidAreaMethod::LegendreQuadrature => "Legendre F, E by adaptive Simpson",
            EllipsoidAreaMethod::Thomsen => "Thomsen p=1.6075",
        }
    }
}

/// Below this b/a ratio an ellipse is a segment (perimeter 4a) and an
/// ellipsoid with c/b below it a flat ellipse (area 2πab) to f64 precision:
/// the corrections are O(t² ln t), far under one ulp.
const FLAT_RATIO: f64 = 1e-150;

/// Perimeter of an ellipse with semi-axes `a` and `b` (any order, >= 0).
pub fn ellipse_perimeter(a: f64, b: f64, method: PerimeterMethod) -> f64 {
    let (major, minor) = (a.abs().max(b.abs()), a.abs().min(b.abs()));
    if a.is_nan() || b.is_nan() {
        return f64::NAN;
    }
    if major == 0.0 || major.is_infinite() {
        return 4.0 * major;
    }
    // Work on the unit-major ellipse so nothing can overflow.
    let ratio = minor / major;
    major * unit_ellipse_perimeter(ratio, method)
}

fn unit_ellipse_perimeter(ratio: f64, method: PerimeterMethod) -> f64 {
    let h = ((1.0 - ratio) / (1.0 + ratio)).powi(2);
    match method {
        PerimeterMethod::Agm => {
            if ratio < FLAT_RATIO {
                return 4.0;
            }
            let (mean, sum) = agm_with_sum(1.0, ratio);
            2.0 * PI * (1.0 - sum) / mean
        }
        PerimeterMethod::Carlson => 8.0 * carlson_rg(0.0, 1.0, ratio * ratio),
        PerimeterMethod::RamanujanI => {
            PI * (3.0 * (1.0 + ratio) - ((3.0 + ratio) * (1.0 + 3.0 * ratio)).sqrt())
        }
        PerimeterMethod::RamanujanII => {
            PI * (1.0 + ratio) * (1.0 + 3.0 * h / (10.0 + (4.0 - 3.0 * h).sqrt()))
        }
        PerimeterMethod::GaussKummer { terms } => {
            // Σ binom(1/2, n)² hⁿ; binom(1/2, n) by its ratio recurrence.
            let mut binomial = 1.0;
            let mut power = 1.0;
            let mut sum = 0.0;
            for n in 0..terms.max(1) {
                if n > 0 {
                    binomial *= (0.5 - (n - 1) as f64) / n as f64;
                    power *= h;
                }
                sum += binomial * binomial * power;
            }
            PI * (1.0 + ratio) * sum
        }
    }
}

/// Surface area of an ellipsoid with semi-axes `a`, `b`, `c` (any order, >= 0).
pub fn ellipsoid_area(a: f64, b: f64, c: f64, method: EllipsoidAreaMethod) -> f64 {
    if a.is_nan() || b.is_nan() || c.is_nan() {
        return f64::NAN;
    }
    let mut axes = [a.abs(), b.abs(), c.abs()];
    axes.sort_by(|x, y| y.total_cmp(x));
    let [major, middle, minor] = axes;
    if major.is_infinite() {
        return if middle == 0.0 {
            f64::NAN
        } else {
            f64::INFINITY
        };
    }
    if middle == 0.0 {
        // A segment or a point has no area.
        return 0.0;
    }
    let (b, c) = (middle / major, minor / major);
    major * major * unit_ellipsoid_area(b, c, method)
}

/// Area of the ellipsoid with semi-axes 1 >= b >= c, b > 0.
fn unit_ellipsoid_area(b: f64, c: f64, method: EllipsoidAreaMethod) -> f64 {
    match method {
        EllipsoidAreaMethod::Carlson => {
            if c / b < FLAT_RATIO {
                return 2.0 * PI * b;
            }
            4.0 * PI * b * carlson_rg(c * c, (c / b) * (c / b), 1.0)
        }
        EllipsoidAreaMethod::Thomsen => {
            const P: f64 = 1.6075;
            let (bp, cp) = (b.powf(P), c.powf(P));
            4.0 * PI * ((bp + cp + bp * cp) / 3.0).powf(1.0 / P)
        }
        EllipsoidAreaMethod::LegendreQuadrature => legendre_ellipsoid_area(b, c),
    }
}

/// 2πc² + (2πab/sin φ)(E(φ,k) sin²φ + F(φ,k) cos²φ), cos φ = c/a, for a = 1.
///
/// The integrands are written with k'² = 1 − k² = c²(1 − b²) / (b²(1 − c²)),
/// computed directly: 1 − k² sin²t = cos²t + k'² sin²t, so a flat ellipsoid
/// (k → 1) leaves a sharp but finite peak b/c at t = φ instead of 1/√0.
fn legendre_ellipsoid_area(b: f64, c: f64) -> f64 {
    if c >= 1.0 {
        return 4.0 * PI;
    }
    let sin_phi = ((1.0 - c) * (1.0 + c)).sqrt();
    let phi = sin_phi.atan2(c);
    let complement = (c / b).powi(2) * ((1.0 - b) * (1.0 + b)) / (sin_phi * sin_phi);
    let radicand = |t: f64| t.cos().powi(2) + complement * t.sin().powi(2);
    let tolerance = 1e-13;
    let second_kind = adaptive_simpson(&|t| radicand(t).sqrt(), phi, tolerance);
    let first_kind = adaptive_simpson(&|t| 1.0 / radicand(t).sqrt(), phi, tolerance);
    2.0 * PI * c * c
        + 2.0 * PI * b / sin_phi * (second_kind * sin_phi * sin_phi + first_kind * c * c)
}

/// ∫₀^end f by adaptive Simpson with Richardson correction, to a relative
/// `tolerance`, refining at most 48 levels deep (then accepting the estimate).
fn adaptive_simpson(f: &dyn Fn(f64) -> f64, end: f64, tolerance: f64) -> f64 {
    fn refine(
        f: &dyn Fn(f64) -> f64,
        [low, mid, high]: [f64; 3],
        [f_low, f_mid, f_high]: [f64; 3],
        whole: f64,
        tolerance: f64,
        depth: u32,
    ) -> f64 {
        let (left_mid, right_mid) = ((low + mid) / 2.0, (mid + high) / 2.0);
        let (f_left, f_right) = (f(left_mid), f(right_mid));
        let left = (mid - low) / 6.0 * (f_low + 4.0 * f_left + f_mid);
        let right = (high - mid) / 6.0 * (f_mid + 4.0 * f_right + f_high);
        let delta = left + right - whole;
        if depth == 0 || delta.abs() <= 15.0 * tolerance * (left + right).abs() {
            return left + right + delta / 15.0;
        }
        refine(
            f,
            [low, left_mid, mid],
            [f_low, f_left, f_mid],
            left,
            tolerance,
            depth - 1,
        ) + refine(
            f,
            [mid, right_mid, high],
            [f_mid, f_right, f_high],
            right,
            tolerance,
            depth - 1,
        )
    }
    let mid = end / 2.0;
    let values = [f(0.0), f(mid), f(end)];
    let whole = end / 6.0 * (values[0] + 4.0 * values[1] + values[2]);
    refine(f, [0.0, mid, end], values, whole, tolerance, 48)
}

/// A vector split as `unit × 2^exponent` with its largest component in [1, 2).
/// A zero vector has exponent -inf; non-finite vectors are left unscaled.
fn split_vector(vector: DVec3) -> (DVec3, f64) {
    let largest = vector.abs().max_element();
    if largest == 0.0 {
        return (DVec3::ZERO, f64::NEG_INFINITY);
    }
    if !largest.is_finite() {
        return (vector, 0.0);
    }
    let exponent = Scaled::from_f64(largest).log2_abs().floor();
    (scale_by_pow2(vector, -exponent), exponent)
}

/// `vector × 2^power` in two exact steps (a single 2^power may not exist in f64).
fn scale_by_pow2(vector: DVec3, power: f64) -> DVec3 {
    if power == f64::NEG_INFINITY {
        return DVec3::ZERO;
    }
    let power = power.clamp(-3000.0, 3000.0) as i32;
    let first = power / 2;
    vector * 2f64.powi(first) * 2f64.powi(power - first)
}

/// |a × b| for vectors of any magnitude.
fn cross_length(a: DVec3, b: DVec3) -> Scaled {
    let (a_unit, a_exponent) = split_vector(a);
    let (b_unit, b_exponent) = split_vector(b);
    Scaled::from_f64(a_unit.cross(b_unit).length()).mul_pow2(a_exponent + b_exponent)
}

fn magnitude(value: f64) -> Scaled {
    Scaled::from_f64(value).abs()
}

/// RectLight: `width` along local X times `height` along local Y, under the
/// transform's linear part: |w·X × h·Y| (exact for any shear).
pub fn rect_area(width: f64, height: f64, linear: DMat3) -> Scaled {
    magnitude(width) * magnitude(height) * cross_length(linear.x_axis, linear.y_axis)
}

/// DiskLight: the image of a disk of `radius` in the local XY plane is an
/// ellipse of area π·r²·|X × Y| (exact: area scales by the in-plane Jacobian).
pub fn disk_area(radius: f64, linear: DMat3) -> Scaled {
    magnitude(radius)
        * magnitude(radius)
        * Scaled::from_f64(PI)
        * cross_length(linear.x_axis, linear.y_axis)
}

/// SphereLight: the image of a sphere of `radius` is an ellipsoid whose
/// semi-axes are r·σᵢ, the singular values of the linear part.
pub fn sphere_area(radius: f64, linear: DMat3, method: EllipsoidAreaMethod) -> Scaled {
    let (normalized, exponent) = split_matrix(linear);
    let [a, b, c] = singular_values(normalized);
    (magnitude(radius) * magnitude(radius) * Scaled::from_f64(ellipsoid_area(a, b, c, method)))
        .mul_pow2(2.0 * exponent)
}

/// CylinderLight, lateral surface only (the caps do not emit): `length` along
/// local X, `radius` in local YZ.
///
/// The surface x·X + r(cos θ·Y + sin θ·Z) has area element
/// r·|cos θ (X×Z) − sin θ (X×Y)| dθ dx, so the area is
/// length · r · perimeter of the ellipse with conjugate semi-diameters X×Z and
/// X×Y (the cross-section perpendicular to the axis, times |X|). Exact under
/// shear as well.
pub fn cylinder_lateral_area(
    length: f64,
    radius: f64,
    linear: DMat3,
    method: PerimeterMethod,
) -> Scaled {
    let (axis, axis_exponent) = split_vector(linear.x_axis);
    let (y_unit, y_exponent) = split_vector(linear.y_axis);
    let (z_unit, z_exponent) = split_vector(linear.z_axis);
    let section_exponent = y_exponent.max(z_exponent);
    let sizes = magnitude(length) * magnitude(radius);
    if section_exponent == f64::NEG_INFINITY || axis_exponent == f64::NEG_INFINITY {
        // The cross-section or the axis collapsed to nothing.
        return sizes * Scaled::from_f64(0.0);
    }
    let first = axis.cross(scale_by_pow2(z_unit, z_exponent - section_exponent));
    let second = axis.cross(scale_by_pow2(y_unit, y_exponent - section_exponent));
    let perimeter = conjugate_ellipse_perimeter(first, second, method);
    (sizes * Scaled::from_f64(perimeter)).mul_pow2(axis_exponent + section_exponent)
}

/// Perimeter of the ellipse traced by cos θ·p + sin θ·q.
///
/// Its semi-axes A >= B satisfy A² + B² = |p|² + |q|² and A·B = |p × q|, so
/// A ± B = √(s ± 2d); B is then taken as d / A, which stays accurate when the
/// ellipse is very flat.
fn conjugate_ellipse_perimeter(p: DVec3, q: DVec3, method: PerimeterMethod) -> f64 {
    let squares = p.length_squared() + q.length_squared();
    let product = p.cross(q).length();
    let sum = (squares + 2.0 * product).sqrt();
    let difference = (squares - 2.0 * product).max(0.0).sqrt();
    let major = (sum + difference) / 2.0;
    let minor = if major > 0.0 { product / major } else { 0.0 };
    ellipse_perimeter(major, minor, method)
}

/// A matrix split as `normalized × 2^exponent`, its largest entry in [1, 2).
fn split_matrix(matrix: DMat3) -> (DMat3, f64) {
    let largest = [matrix.x_axis, matrix.y_axis, matrix.z_axis]
        .map(|column| column.abs().max_element())
        .into_iter()
        .fold(0.0, f64::max);
    if largest == 0.0 || !largest.is_finite() {
        return (matrix, 0.0);
    }
    let exponent = Scaled::from_f64(largest).log2_abs().floor();
    let scale = |column| scale_by_pow2(column, -exponent);
    (
        DMat3::from_cols(
            scale(matrix.x_axis),
            scale(matrix.y_axis),
            scale(matrix.z_axis),
        ),
        exponent,
    )
}

/// Singular values of a 3x3 matrix, largest first, by one-sided (Hestenes)
/// Jacobi rotations of its columns.
///
/// Unlike the eigenvalues of MᵀM, this keeps small singular values to high
/// relative accuracy whenever the columns are well scaled, e.g. for the usual
/// translate · rotate · scale composition, even at axis ratios of 1e12.
pub fn singular_values(matrix: DMat3) -> [f64; 3] {
    let mut columns = [matrix.x_axis, matrix.y_axis, matrix.z_axis];
    if columns.iter().any(|column| !column.is_finite()) {
        // Rotations of infinite columns are meaningless; report "unknown".
        return [f64::NAN; 3];
    }
    for _sweep in 0..32 {
        let mut rotated = false;
        for (i, j) in [(0, 1), (0, 2), (1, 2)] {
            let alpha = columns[i].length_squared();
            let beta = columns[j].length_squared();
            let gamma = columns[i].dot(columns[j]);
            if gamma == 0.0 || gamma.abs() <= f64::EPSILON * (alpha * beta).sqrt() {
                continue;
            }
            rotated = true;
            let zeta = (beta - alpha) / (2.0 * gamma);
            let tangent = if zeta.abs() > 1e150 {
                0.5 / zeta
            } else {
                zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt())
            };
            let cosine = 1.0 / (1.0 + tangent * tangent).sqrt();
            let sine = cosine * tangent;
            let (left, right) = (columns[i], columns[j]);
            columns[i] = left * cosine - right * sine;
            columns[j] = left * sine + right * cosine;
        }
        if !rotated {
            break;
        }
    }
    let mut values = columns.map(DVec3::length);
    values.sort_by(|a, b| b.total_cmp(a));
    values
}

/// DistantLight: θ = clamp(angle/2, 0, π) in radians; 1 when θ = 0,
/// π·sin²θ up to π/2, (2 − sin²θ)·π beyond (the schema's piecewise rule).
///
/// Note the jump at 0: any positive angle gives π·sin²θ → 0, an angle of
/// exactly 0 gives 1. f64: an f32 angle of 1e-20° gives ~2.4e-44, fine in f64
/// but a subnormal in f32.
pub fn distant_size_factor(angle_degrees: f64) -> f64 {
    if angle_degrees.is_nan() {
        return f64::NAN;
    }
    let half_angle = (angle_degrees.to_radians() / 2.0).clamp(0.0, PI);
    if half_angle == 0.0 {
        return 1.0;
    }
    let sin_squared = half_angle.sin().powi(2);
    if half_angle <= PI / 2.0 {
        PI * sin_squared
    } else {
        (2.0 - sin_squared) * PI
    }
}

/// A mesh light's geometry: `points` (local space) with USD's
/// `faceVertexCounts` / `faceVertexIndices` topology.
#[derive(Clone, Copy, Debug)]
pub struct MeshGeometry<'a> {
    pub points: &'a [[f64; 3]],
    pub face_vertex_counts: &'a [i64],
    pub face_vertex_indices: &'a [i64],
}

/// The area of a mesh and what was assumed to get it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshArea {
    pub area: Scaled,
    /// Faces with fewer than 3 vertices or zero area.
    pub degenerate_faces: usize,
    /// Polygons whose vertices do not lie in one plane (within 1e-4 radians);
    /// their area is that of the fan triangulation renderers use.
    pub non_planar_faces: usize,
}

/// Why a mesh's area cannot be computed.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum MeshError {
    /// A face has a negative vertex count.
    NegativeCount { face: usize, count: i64 },
    /// The counts add up to a different number than there are indices.
    CountMismatch { counted: u64, indices: usize },
    /// An index points outside `points`.
    IndexOutOfRange {
        face: usize,
        index: i64,
        points: usize,
    },
}

impl std::fmt::Display for MeshError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MeshError::NegativeCount { face, count } => {
                write!(f, "face {face} has a negative vertex count {count}")
            }
            MeshError::CountMismatch { counted, indices } => write!(
                f,
                "faceVertexCounts add up to {counted} but there are {indices} faceVertexIndices"
            ),
            MeshError::IndexOutOfRange {
                face,
                index,
                points,
            } => write!(
                f,
                "face {face} uses point {index} but there are {points} points"
            ),
        }
    }
}

impl std::error::Error for MeshError {}

/// Sine of the largest angle between a fan triangle's normal and the
/// polygon's normal for which the polygon still counts as planar.
const PLANAR_SINE: f64 = 1e-4;

/// Sum of world-space face areas. Triangles are exact; planar polygons use
/// the vector area ½|Σ pᵢ × pᵢ₊₁|, exact for any simple polygon, concave too;
/// non-planar polygons use the fan from their first vertex (what Hydra and
/// most renderers triangulate to). Subdivision surfaces are measured on their
/// control cage: the limit surface is smaller, by an amount that depends on
/// the scheme and creases, which renderers that subdivide will not match.
pub fn mesh_area(mesh: MeshGeometry<'_>, linear: DMat3) -> Result<MeshArea, MeshError> {
    let mut counted: u64 = 0;
    for (face, &count) in mesh.face_vertex_counts.iter().enumerate() {
        let count = u64::try_from(count).map_err(|_| MeshError::NegativeCount { face, count })?;
        // Saturate: a sum past u64 cannot match any index array anyway.
        counted = counted.saturating_add(count);
    }
    if counted != mesh.face_vertex_indices.len() as u64 {
        return Err(MeshError::CountMismatch {
            counted,
            indices: mesh.face_vertex_indices.len(),
        });
    }
    let (normalized, exponent) = split_matrix(linear);
    let cofactor = cofactor(normalized);
    let mut total = 0.0;
    let mut degenerate_faces = 0;
    let mut non_planar_faces = 0;
    let mut start = 0usize;
    let mut corners = Vec::new();
    for (face, &count) in mesh.face_vertex_counts.iter().enumerate() {
        let count = count as usize;
        corners.clear();
        for &index in &mesh.face_vertex_indices[start..start + count] {
            let point = usize::try_from(index)
                .ok()
                .and_then(|at| mesh.points.get(at))
                .ok_or(MeshError::IndexOutOfRange {
                    face,
                    index,
                    points: mesh.points.len(),
                })?;
            corners.push(DVec3::from_array(*point));
        }
        start += count;
        let face_area = polygon_area(&corners, cofactor, &mut non_planar_faces);
        if face_area == 0.0 {
            degenerate_faces += 1;
        }
        total += face_area;
    }
    Ok(MeshArea {
        area: Scaled::from_f64(total).mul_pow2(2.0 * exponent),
        degenerate_faces,
        non_planar_faces,
    })
}

/// The cofactor matrix [Y×Z, Z×X, X×Y] of a linear map L = [X, Y, Z]:
/// (L a) × (L b) = cofactor · (a × b).
fn cofactor(linear: DMat3) -> DMat3 {
    let (x, y, z) = (linear.x_axis, linear.y_axis, linear.z_axis);
    DMat3::from_cols(y.cross(z), z.cross(x), x.cross(y))
}

/// World area of one polygon; counts it in `non_planar_faces` when it bends.
///
/// Cross products are taken in local space (edges of f32 points, exact in
/// f64) and only then mapped by the cofactor matrix, because crossing world
/// edges of a strongly anisotropic transform (a 1e12 needle) cancels almost
/// all their digits.
fn polygon_area(corners: &[DVec3], cofactor: DMat3, non_planar_faces: &mut usize) -> f64 {
    let Some((&origin, rest)) = corners.split_first() else {
        return 0.0;
    };
    let edges: Vec<DVec3> = rest.iter().map(|corner| *corner - origin).collect();
    let fan: Vec<DVec3> = edges
        .windows(2)
        .map(|pair| cofactor * pair[0].cross(pair[1]))
        .collect();
    let vector_area: DVec3 = fan.iter().copied().sum();
    let fan_area: f64 = fan.iter().map(|normal| normal.length()).sum::<f64>() / 2.0;
    if fan.len() <= 1 {
        return fan_area;
    }
    let normal = vector_area.normalize_or_zero();
    let planar = normal != DVec3::ZERO
        && fan
            .iter()
            .all(|triangle| triangle.cross(normal).length() <= PLANAR_SINE * triangle.length());
    if planar {
        vector_area.length() / 2.0
    } else {
        *non_planar_faces += 1;
        fan_area
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(actual: f64, expected: f64, relative: f64) -> bool {
        ((actual - expected) / expected).abs() <= relative
    }

    #[test]
    fn circles_and_spheres_are_exact_for_every_method() {
        for method in [
            PerimeterMethod::Agm,
            PerimeterMethod::Carlson,
            PerimeterMethod::RamanujanI,
            PerimeterMethod::RamanujanII,
            PerimeterMethod::GaussKummer { terms: 4 },
        ] {
            assert!(
                close(ellipse_perimeter(2.0, 2.0, method), 4.0 * PI, 1e-15),
                "{method:?}"
            );
            assert!(
                close(ellipse_perimeter(3.0, 0.0, method), 12.0, 0.01),
                "{method:?}"
            );
        }
        for method in [
            EllipsoidAreaMethod::Carlson,
            EllipsoidAreaMethod::LegendreQuadrature,
            EllipsoidAreaMethod::Thomsen,
        ] {
            assert!(
                close(ellipsoid_area(2.0, 2.0, 2.0, method), 16.0 * PI, 1e-14),
                "{method:?}"
            );
            assert_eq!(ellipsoid_area(2.0, 0.0, 0.0, method), 0.0);
        }
        assert!(close(
            ellipsoid_area(2.0, 3.0, 0.0, EllipsoidAreaMethod::Carlson),
            12.0 * PI,
            1e-15
        ));
    }

    #[test]
    fn singular_values_of_rotated_scale() {
        let rotation = DMat3::from_euler(glam::EulerRot::XYZ, 0.3, -1.1, 2.0);
        let matrix = rotation * DMat3::from_diagonal(DVec3::new(1e-6, 1e6, 3.0));
        let [a, b, c] = singular_values(matrix);
        assert!(
            close(a, 1e6, 1e-15) && close(b, 3.0, 1e-15) && close(c, 1e-6, 1e-13),
            "{a} {b} {c}"
        );
    }

    #[test]
    fn distant_size_factor_pieces_meet() {
        assert_eq!(distant_size_factor(0.0), 1.0);
        assert_eq!(distant_size_factor(-5.0), 1.0);
        assert!(close(distant_size_factor(180.0), PI, 1e-15));
        assert!(close(distant_size_factor(360.0), 2.0 * PI, 1e-15));
        assert!(close(distant_size_factor(1e9), 2.0 * PI, 1e-15));
        assert!(distant_size_factor(f64::NAN).is_nan());
    }

    #[test]
    fn concave_planar_polygon_uses_its_own_area() {
        // An L shape of area 3 (three unit squares), whose fan from corner 0 overlaps.
        let points = [
            [0.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [2.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
            [1.0, 2.0, 0.0],
            [0.0, 2.0, 0.0],
        ];
        let mesh = MeshGeometry {
            points: &points,
            face_vertex_counts: &[6],
            face_vertex_indices: &[0, 1, 2, 3, 4, 5],
        };
        let area = mesh_area(mesh, DMat3::IDENTITY).expect("valid mesh");
        assert_eq!(area.area.to_f64(), 3.0);
        assert_eq!(area.non_planar_faces, 0);
    }

    #[test]
    fn broken_topology_is_an_error_not_a_panic() {
        let points = [[0.0; 3]; 3];
        let bad_index = MeshGeometry {
            points: &points,
            face_vertex_counts: &[3],
            face_vertex_indices: &[0, 1, 7],
        };
        assert!(matches!(
            mesh_area(bad_index, DMat3::IDENTITY),
            Err(MeshError::IndexOutOfRange { .. })
        ));
        let negative = MeshGeometry {
            points: &points,
            face_vertex_counts: &[-3],
            face_vertex_indices: &[],
        };
        assert!(matches!(
            mesh_area(negative, DMat3::IDENTITY),
            Err(MeshError::NegativeCount { .. })
        ));
        let huge = MeshGeometry {
            points: &points,
            face_vertex_counts: &[i64::MAX, i64::MAX, 3],
            face_vertex_indices: &[0, 1, 2],
        };
        assert!(matches!(
            mesh_area(huge, DMat3::IDENTITY),
            Err(MeshError::CountMismatch { .. })
        ));
        let short = MeshGeometry {
            points: &points,
            face_vertex_counts: &[4],
            face_vertex_indices: &[0, 1, 2],
        };
        assert!(matches!(
            mesh_area(short, DMat3::IDENTITY),
            Err(MeshError::CountMismatch { .. })
        ));
    }
}
