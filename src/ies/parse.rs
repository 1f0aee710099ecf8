//! The LM-63 reader: header lines, the tilt block, then the delimited numbers.

use std::io;
use std::path::Path;

use super::scan::{Scanner, Token};
use super::{
    HorizontalSymmetry, IesError, IesHeader, IesProfile, Keyword, LampLumens, PhotometricType,
    Tilt, TiltData, TiltLoad, Units, Version,
};

/// Upper bounds that keep a corrupt count from asking for absurd work or memory.
const MAX_ANGLES: usize = 100_000;
const MAX_CANDELA_VALUES: usize = 10_000_000;
const MAX_LAMPS: usize = 100_000;
const MAX_TILT_ANGLES: usize = 10_000;

/// Angles within this many degrees of a conventional value (0, 90, 180, ...) count as that
/// value: writers print angles with a few decimals.
const ANGLE_TOLERANCE: f64 = 1e-4;

pub(crate) fn angle_is(angle: f64, expected: f64) -> bool {
    (angle - expected).abs() <= ANGLE_TOLERANCE
}

/// Reads an LM-63 file. A `TILT=<file>` is recorded but not loaded; use
/// [`parse_with_loader`] to load it.
pub fn parse(bytes: &[u8]) -> Result<IesProfile, IesError> {
    let mut scanner = Scanner::new(bytes);
    let lines = header_lines(&mut scanner)?;
    let mut numbers = Numbers { scanner };
    let tilt = match lines.tilt {
        TiltLine::None => Tilt::None,
        TiltLine::Include => Tilt::Included(tilt_block(&mut numbers)?),
        TiltLine::File(file) => Tilt::External {
            file,
            resolved: None,
            load: TiltLoad::NotAttempted,
        },
    };
    photometric_block(
        numbers,
        lines.version,
        lines.free_text,
        lines.keywords,
        tilt,
    )
}

/// Reads an LM-63 file found at `ies_path`, loading a `TILT=<file>` relative to the IES
/// file's directory with `loader`. A tilt file that cannot be read or parsed does not fail
/// the profile: it is reported as [`TiltLoad::Failed`].
pub fn parse_with_loader<F>(
    bytes: &[u8],
    ies_path: &Path,
    loader: F,
) -> Result<IesProfile, IesError>
where
    F: Fn(&Path) -> io::Result<Vec<u8>>,
{
    let mut profile = parse(bytes)?;
    if let Tilt::External {
        file,
        resolved,
        load,
    } = &mut profile.header.tilt
    {
        let path = ies_path.parent().unwrap_or(Path::new("")).join(&*file);
        *load = match loader(&path) {
            Ok(tilt_bytes) => match tilt_block(&mut Numbers {
                scanner: Scanner::new(&tilt_bytes),
            }) {
                Ok(data) => TiltLoad::Loaded(data),
                Err(error) => TiltLoad::Failed(IesError {
                    message: format!("tilt file `{}`: {}", path.display(), error.message),
                    ..error
                }),
            },
            Err(error) => TiltLoad::Failed(IesError {
                line: 0,
                column: 0,
                message: format!("cannot read tilt file `{}`: {error}", path.display()),
            }),
        };
        *resolved = Some(path);
    }
    Ok(profile)
}

enum TiltLine {
    None,
    Include,
    File(String),
}

struct HeaderLines {
    version: Version,
    free_text: Vec<String>,
    keywords: Vec<Keyword>,
    tilt: TiltLine,
}

/// Text from the header: UTF-8 when it is valid, else Latin-1 (each byte one character).
fn decode(bytes: &[u8]) -> String {
    match std::str::from_utf8(bytes) {
        Ok(text) => text.to_owned(),
        Err(_) => bytes.iter().map(|&b| char::from(b)).collect(),
    }
}

fn error(location: (u32, u32), message: impl Into<String>) -> IesError {
    IesError {
        line: location.0,
        column: location.1,
        message: message.into(),
    }
}

/// The version named by a format line, `Ok(None)` for an LM-63-1986 file (free text).
fn version_of(first_line: &[u8]) -> Result<Option<Version>, String> {
    let text = first_line.trim_ascii();
    const FORMAT_LINES: [(&[u8], Version); 4] = [
        (b"IESNA:LM-63-1995", Version::Lm63_1995),
        (b"IESNA:LM-63-2002", Version::Lm63_2002),
        (b"IES:LM-63-2019", Version::Lm63_2019),
        (b"IESNA91", Version::Lm63_1991),
    ];
    if let Some(&(_, version)) = FORMAT_LINES.iter().find(|(tag, _)| text.starts_with(tag)) {
        return Ok(Some(version));
    }
    if text.starts_with(b"IESNA:") || text.starts_with(b"IES:") {
        return Err(format!(
            "expected IESNA91, IESNA:LM-63-1995, IESNA:LM-63-2002 or IES:LM-63-2019, found `{}`",
            shown(text)
        ));
    }
    Ok(None)
}

/// Reads the format line, keywords and free text up to and including the `TILT=` line.
fn header_lines(scanner: &mut Scanner) -> Result<HeaderLines, IesError> {
    let mut version = Version::Lm63_1986;
    let mut free_text = Vec::new();
    let mut keywords: Vec<Keyword> = Vec::new();
    // The first line is the format line, or already free text in an LM-63-1986 file.
    let mut pending = None;
    if let Some((line, number)) = scanner.next_line() {
        let line = line.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(line);
        match version_of(line) {
            Ok(Some(found)) => version = found,
            Ok(None) => pending = Some((line, number)),
            Err(message) => return Err(error((number, 1), message)),
        }
    }
    loop {
        let Some((line, number)) = pending.take().or_else(|| scanner.next_line()) else {
            return Err(error(
                scanner.location(),
                "expected a line starting with TILT= before end of file",
            ));
        };
        let text = line.trim_ascii_start();
        let indent = u32::try_from(line.len() - text.len()).unwrap_or(u32::MAX);
        if let Some(spec) = text.strip_prefix(b"TILT=") {
            let tilt = tilt_line(spec.trim_ascii()).ok_or_else(|| {
                error(
                    (number, indent.saturating_add(6)),
                    "expected NONE, INCLUDE or a file name after TILT=",
                )
            })?;
            return Ok(HeaderLines {
                version,
                free_text,
                keywords,
                tilt,
            });
        }
        if let Some(keyword_text) = text.strip_prefix(b"[") {
            let location = (number, indent.saturating_add(1));
            let keyword =
                keyword_line(keyword_text, number).map_err(|message| error(location, message))?;
            if keyword.name == "MORE" {
                let previous = keywords.last_mut().ok_or_else(|| {
                    error(
                        location,
                        "expected a keyword before [MORE], which continues the previous keyword's value",
                    )
                })?;
                previous.value.push('\n');
                previous.value.push_str(&keyword.value);
            } else {
                keywords.push(keyword);
            }
        } else if !text.is_empty() {
            free_text.push(decode(line.trim_ascii_end()));
        }
    }
}

fn tilt_line(spec: &[u8]) -> Option<TiltLine> {
    if spec.is_empty() {
        None
    } else if spec.eq_ignore_ascii_case(b"NONE") {
        Some(TiltLine::None)
    } else if spec.eq_ignore_ascii_case(b"INCLUDE") {
        Some(TiltLine::Include)
    } else {
        Some(TiltLine::File(decode(spec)))
    }
}

/// `NAME] value` (the text after the opening bracket).
fn keyword_line(text: &[u8], line: u32) -> Result<Keyword, String> {
    let close = text
        .iter()
        .position(|&b| b == b']')
        .ok_or("expected `]` to close the keyword name")?;
    let name = decode(&text[..close]).trim().to_owned();
    if name.is_empty() {
        return Err("expected a keyword name between `[` and `]`".to_owned());
    }
    Ok(Keyword {
        name,
        value: decode(text[close + 1..].trim_ascii()),
        line,
    })
}

/// A token as shown in a message: Latin-1 decoded, cut to a readable length.
fn shown(text: &[u8]) -> String {
    const LIMIT: usize = 24;
    let mut shown: String = text.iter().take(LIMIT).map(|&b| char::from(b)).collect();
    if text.len() > LIMIT {
        shown.push('…');
    }
    shown
}

fn numbers_found(count: usize) -> String {
    match count {
        1 => "found 1 number".to_owned(),
        _ => format!("found {count} numbers"),
    }
}

/// A number read from the file and where it was written.
#[derive(Clone, Copy)]
struct Located {
    value: f64,
    location: (u32, u32),
}

/// The delimited numbers after the tilt line.
struct Numbers<'a> {
    scanner: Scanner<'a>,
}

impl<'a> Numbers<'a> {
    fn token(&mut self, what: &str) -> Result<Token<'a>, IesError> {
        self.scanner.next_token().ok_or_else(|| {
            error(
                self.scanner.last_token_end(),
                format!("expected {what} before end of file"),
            )
        })
    }

    /// A finite number, or an error naming `what` was expected.
    fn real(&mut self, what: &str) -> Result<Located, IesError> {
        let token = self.token(what)?;
        finite_number(&token, || what.to_owned())
    }

    /// A whole number in `min..=max` (written as an integer or as `10.0`).
    fn whole(&mut self, what: &str, min: usize, max: usize) -> Result<(usize, Located), IesError> {
        let number = self.real(what)?;
        let value = number.value;
        if value.fract() != 0.0 || value < min as f64 || value > max as f64 {
            return Err(error(
                number.location,
                format!("expected {what}, a whole number from {min} to {max}, found {value}"),
            ));
        }
        Ok((value as usize, number))
    }

    /// `count` finite numbers: `singular` and `plural` name them in messages.
    fn reals(
        &mut self,
        count: usize,
        singular: &str,
        plural: &str,
    ) -> Result<Vec<Located>, IesError> {
        let mut values = Vec::with_capacity(count.min(4096));
        for index in 0..count {
            let Some(token) = self.scanner.next_token() else {
                return Err(error(
                    self.scanner.last_token_end(),
                    format!(
                        "expected {count} {plural}, {} before end of file",
                        numbers_found(index)
                    ),
                ));
            };
            values.push(finite_number(&token, || {
                format!("{singular} {} of {count}", index + 1)
            })?);
        }
        Ok(values)
    }
}

fn finite_number(token: &Token, what: impl Fn() -> String) -> Result<Located, IesError> {
    let location = (token.line, token.column);
    let parsed = std::str::from_utf8(token.text)
        .ok()
        .and_then(|text| text.parse::<f64>().ok());
    match parsed {
        Some(value) if value.is_finite() => Ok(Located { value, location }),
        Some(_) => Err(error(
            location,
            format!(
                "expected a finite number for {}, found `{}`",
                what(),
                shown(token.text)
            ),
        )),
        None => Err(error(
            location,
            format!(
                "expected {} (a number), found `{}`",
                what(),
                shown(token.text)
            ),
        )),
    }
}

fn increasing(angles: &[Located], plural: &str) -> Result<(), IesError> {
    for pair in angles.windows(2) {
        if pair[1].value <= pair[0].value {
            return Err(error(
                pair[1].location,
                format!(
                    "expected {plural} in increasing order, found {} after {}",
                    pair[1].value, pair[0].value
                ),
            ));
        }
    }
    Ok(())
}

fn tilt_block(numbers: &mut Numbers) -> Result<TiltData, IesError> {
    let (geometry, _) = numbers.whole("the lamp-to-luminaire geometry", 1, 3)?;
    let (count, _) = numbers.whole("the number of tilt angles", 1, MAX_TILT_ANGLES)?;
    let angles = numbers.reals(count, "tilt angle", "tilt angles")?;
    increasing(&angles, "tilt angles")?;
    let factors = numbers.reals(count, "tilt factor", "tilt multiplying factors")?;
    Ok(TiltData {
        lamp_to_luminaire_geometry: geometry as u8,
        angles: angles.iter().map(|a| a.value).collect(),
        factors: factors.iter().map(|f| f.value).collect(),
    })
}

/// Which end of an angle list breaks the convention, and how.
pub(crate) struct ConventionFault {
    last: bool,
    message: String,
}

/// The horizontal symmetry an angle list encodes, or why it encodes none.
pub(crate) fn horizontal_symmetry(
    kind: PhotometricType,
    angles: &[f64],
) -> Result<HorizontalSymmetry, ConventionFault> {
    let (Some(&first), Some(&last)) = (angles.first(), angles.last()) else {
        return Err(ConventionFault {
            last: false,
            message: "expected at least one horizontal angle".to_owned(),
        });
    };
    let fault = |last, message: String| Err(ConventionFault { last, message });
    if kind != PhotometricType::C {
        if !angle_is(last, 90.0) {
            return fault(
                true,
                format!(
                    "expected the last horizontal angle of a type A or B profile to be 90, found {last}"
                ),
            );
        }
        return if angle_is(first, -90.0) {
            Ok(HorizontalSymmetry::Hemisphere)
        } else if angle_is(first, 0.0) {
            Ok(HorizontalSymmetry::Lateral)
        } else {
            fault(
                false,
                format!(
                    "expected the first horizontal angle of a type A or B profile to be -90 or 0, found {first}"
                ),
            )
        };
    }
    if angles.len() == 1 {
        return if angle_is(first, 0.0) {
            Ok(HorizontalSymmetry::Rotational)
        } else {
            fault(
                false,
                format!(
                    "expected the only horizontal angle of a type C profile to be 0, found {first}"
                ),
            )
        };
    }
    if angle_is(first, 0.0) {
        if angle_is(last, 90.0) {
            Ok(HorizontalSymmetry::Quadrant)
        } else if angle_is(last, 180.0) {
            Ok(HorizontalSymmetry::Bilateral)
        } else if angle_is(last, 360.0) {
            Ok(HorizontalSymmetry::None)
        } else {
            fault(
                true,
                format!(
                    "expected the last horizontal angle of a type C profile starting at 0 to be 90, 180 or 360, found {last}"
                ),
            )
        }
    } else if angle_is(first, 90.0) {
        if angle_is(last, 270.0) {
            Ok(HorizontalSymmetry::Bilateral90To270)
        } else {
            fault(
                true,
                format!(
                    "expected the last horizontal angle of a type C profile starting at 90 to be 270, found {last}"
                ),
            )
        }
    } else {
        fault(
            false,
            format!(
                "expected the first horizontal angle of a type C profile to be 0 or 90, found {first}"
            ),
        )
    }
}

/// Checks the first and last vertical angles against the photometric type's conventions.
fn check_vertical(kind: PhotometricType, angles: &[Located]) -> Result<(), IesError> {
    let (firsts, lasts, names): (&[f64], &[f64], _) = match kind {
        PhotometricType::C => (&[0.0, 90.0], &[90.0, 180.0], ("0 or 90", "90 or 180", "C")),
        PhotometricType::A | PhotometricType::B => {
            (&[-90.0, 0.0], &[90.0], ("-90 or 0", "90", "A or B"))
        }
    };
    let (Some(first), Some(last)) = (angles.first(), angles.last()) else {
        return Ok(());
    };
    if angles.len() < 2 {
        return Err(error(
            first.location,
            format!(
                "expected at least 2 vertical angles in a type {} profile (first {}, last {}), found 1",
                names.2, names.0, names.1
            ),
        ));
    }
    if !firsts.iter().any(|&a| angle_is(first.value, a)) {
        return Err(error(
            first.location,
            format!(
                "expected the first vertical angle of a type {} profile to be {}, found {}",
                names.2, names.0, first.value
            ),
        ));
    }
    if !lasts.iter().any(|&a| angle_is(last.value, a)) {
        return Err(error(
            last.location,
            format!(
                "expected the last vertical angle of a type {} profile to be {}, found {}",
                names.2, names.1, last.value
            ),
        ));
    }
    Ok(())
}

/// Everything after the tilt data: lamp data, angles and candela values.
fn photometric_block(
    mut numbers: Numbers,
    version: Version,
    free_text: Vec<String>,
    keywords: Vec<Keyword>,
    tilt: Tilt,
) -> Result<IesProfile, IesError> {
    let (lamp_count, _) = numbers.whole("the number of lamps", 1, MAX_LAMPS)?;
    let lumens = numbers.real("the lumens per lamp")?;
    let lumens_per_lamp = if lumens.value == -1.0 {
        LampLumens::Absolute
    } else if lumens.value >= 0.0 {
        LampLumens::Rated(lumens.value)
    } else {
        return Err(error(
            lumens.location,
            format!(
                "expected the lumens per lamp to be -1 (absolute photometry) or at least 0, found {}",
                lumens.value
            ),
        ));
    };
    let multiplier = numbers.real("the candela multiplier")?;
    let (vertical_count, _) = numbers.whole("the number of vertical angles", 1, MAX_ANGLES)?;
    let (horizontal_count, horizontal_count_number) =
        numbers.whole("the number of horizontal angles", 1, MAX_ANGLES)?;
    let value_count = vertical_count * horizontal_count;
    if value_count > MAX_CANDELA_VALUES {
        return Err(error(
            horizontal_count_number.location,
            format!(
                "expected at most {MAX_CANDELA_VALUES} candela values, found counts of \
                 {horizontal_count} horizontal × {vertical_count} vertical angles"
            ),
        ));
    }
    let (kind, _) = numbers.whole("the photometric type (1 = C, 2 = B, 3 = A)", 1, 3)?;
    let photometric_type = match kind {
        1 => PhotometricType::C,
        2 => PhotometricType::B,
        _ => PhotometricType::A,
    };
    let (units, _) = numbers.whole("the units type (1 = feet, 2 = meters)", 1, 2)?;
    let width = numbers.real("the luminous opening width")?.value;
    let length = numbers.real("the luminous opening length")?.value;
    let height = numbers.real("the luminous opening height")?.value;
    let ballast_factor = numbers.real("the ballast factor")?.value;
    let sixth_field = if version >= Version::Lm63_2019 {
        "the file generation type"
    } else {
        "the ballast-lamp photometric factor"
    };
    let lamp_factor = numbers.real(sixth_field)?.value;
    let input_watts = numbers.real("the input watts")?.value;

    let vertical = numbers.reals(vertical_count, "vertical angle", "vertical angles")?;
    let horizontal = numbers.reals(horizontal_count, "horizontal angle", "horizontal angles")?;
    increasing(&vertical, "vertical angles")?;
    check_vertical(photometric_type, &vertical)?;
    increasing(&horizontal, "horizontal angles")?;
    let horizontal_angles: Vec<f64> = horizontal.iter().map(|a| a.value).collect();
    if let Err(fault) = horizontal_symmetry(photometric_type, &horizontal_angles) {
        let culprit = if fault.last {
            horizontal.last()
        } else {
            horizontal.first()
        };
        let location = culprit.map_or(numbers.scanner.location(), |a| a.location);
        return Err(error(location, fault.message));
    }
    let candela_plural = format!(
        "candela values ({horizontal_count} horizontal × {vertical_count} vertical angles)"
    );
    let values = numbers.reals(value_count, "candela value", &candela_plural)?;
    let trailing_data = numbers.scanner.next_token().map(|t| (t.line, t.column));

    let header = IesHeader {
        version,
        free_text,
        keywords,
        tilt,
        lamp_count: lamp_count as u32,
        lumens_per_lamp,
        candela_multiplier: multiplier.value,
        units: if units == 1 {
            Units::Feet
        } else {
            Units::Meters
        },
        width,
        length,
        height,
        ballast_factor,
        ballast_lamp_factor_or_file_generation_type: lamp_factor,
        input_watts,
        trailing_data,
    };
    let scale = header.candela_scale();
    let candela: Vec<f64> = values.iter().map(|v| v.value * scale).collect();
    if let Some(overflow) = candela.iter().find(|c| !c.is_finite()) {
        return Err(error(
            multiplier.location,
            format!(
                "expected candela values times the multiplier and ballast factors ({scale}) \
                 to be finite, found {overflow}"
            ),
        ));
    }
    Ok(IesProfile {
        header,
        photometric_type,
        vertical_angles: vertical.iter().map(|a| a.value).collect(),
        horizontal_angles,
        candela,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = "IESNA:LM-63-2002\n[TEST] t\nTILT=NONE\n1 -1 1 3 1 1 2 0 0 0\n1 1 10\n0 45 90\n0\n100 50 0\n";

    #[test]
    fn minimal_type_c_profile_reads_every_field() {
        let profile = parse(MINIMAL.as_bytes()).expect("valid file");
        assert_eq!(profile.header.version, Version::Lm63_2002);
        assert_eq!(profile.header.lumens_per_lamp, LampLumens::Absolute);
        assert_eq!(profile.header.units, Units::Meters);
        assert_eq!(profile.vertical_angles(), &[0.0, 45.0, 90.0]);
        assert_eq!(
            profile.horizontal_symmetry(),
            HorizontalSymmetry::Rotational
        );
        assert_eq!(profile.candela_column(0), &[100.0, 50.0, 0.0]);
        assert_eq!(profile.header.missing_required_keywords(), vec!["MANUFAC"]);
        assert_eq!(profile.header.trailing_data, None);
    }

    #[test]
    fn counts_written_as_decimals_are_accepted_but_fractions_are_not() {
        let decimal = MINIMAL.replace("1 1 2 0 0 0", "1.0 1 2 0 0 0");
        assert!(parse(decimal.as_bytes()).is_ok());
        let fraction = MINIMAL.replace("1 -1 1 3", "1 -1 1 3.5");
        let error = parse(fraction.as_bytes()).expect_err("fractional count");
        assert_eq!((error.line, error.column), (4, 8));
        assert!(
            error.message.contains("number of vertical angles"),
            "{}",
            error.message
        );
    }

    #[test]
    fn huge_tiny_and_non_finite_numbers() {
        let huge = MINIMAL.replace("100 50 0", "1e308 1e-320 0");
        let profile = parse(huge.as_bytes()).expect("finite extremes are valid");
        assert_eq!(profile.candela(0, 0), Some(1e308));
        assert_eq!(profile.candela(0, 1), Some(1e-320));
        for bad in ["inf", "NaN", "1e999", "-infinity"] {
            let text = MINIMAL.replace("100 50 0", &format!("100 {bad} 0"));
            let error = parse(text.as_bytes()).expect_err(bad);
            assert_eq!((error.line, error.column), (8, 5), "{bad}");
            assert!(
                error.message.starts_with("expected a finite number"),
                "{}",
                error.message
            );
        }
        let overflow = MINIMAL
            .replace("1 -1 1 3", "1 -1 1e300 3")
            .replace("100 50 0", "1e10 1 0");
        let error = parse(overflow.as_bytes()).expect_err("scaled overflow");
        assert_eq!((error.line, error.column), (4, 6));
    }

    #[test]
    fn bom_and_latin1_header_text() {
        let mut bytes = b"\xEF\xBB\xBFIESNA:LM-63-1995\n[LUMINAIRE] B\xFCro\n".to_vec();
        bytes.extend_from_slice(b"TILT=NONE\n1 -1 1 2 1 1 1 0 0 0 1 1 0 0 90 0 1 1\n");
        let profile = parse(&bytes).expect("valid file");
        assert_eq!(profile.header.version, Version::Lm63_1995);
        assert_eq!(profile.header.keywords[0].value, "Büro");
    }

    #[test]
    fn unknown_format_line_is_an_error_on_line_one() {
        let error = parse(b"IESNA:LM-63-2005\nTILT=NONE\n").expect_err("unknown version");
        assert_eq!((error.line, error.column), (1, 1));
    }
}
