//! The IES reader and photometry against the synthetic corpus in `corpus/ies/`.
//!
//! Expected values come from the closed-form intensities `tools/gen_ies_corpus.py` wrote
//! the files from (derived by hand below), from the defect each broken file was made
//! with, and from mpmath (`tools/ies_power_reference.py`).

#[path = "support/ies_reference.rs"]
mod ies_reference;

use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use luxlint::ies::{
    Aim, HorizontalSymmetry, IesCache, IesError, IesProfile, LampLumens, PhotometricType,
    PowerMethod, Tilt, TiltLoad, Version, parse, parse_with_loader,
};

fn corpus_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("corpus/ies")
        .join(name)
}

fn read(name: &str) -> Vec<u8> {
    std::fs::read(corpus_path(name)).unwrap_or_else(|e| panic!("corpus file {name}: {e}"))
}

fn load(name: &str) -> IesProfile {
    parse(&read(name)).unwrap_or_else(|e| panic!("{name} should parse: {e}"))
}

fn assert_close(actual: f64, expected: f64, relative: f64, what: &str) {
    let error = ((actual - expected) / expected).abs();
    assert!(
        error <= relative,
        "{what}: {actual} vs {expected} (relative error {error:e} > {relative:e})"
    );
}

/// Each corpus file and the line its error is reported on (None: it parses).
const CORPUS: &[(&str, Option<u32>)] = &[
    ("asymmetric.ies", None),
    ("crlf_latin1.ies", None),
    ("downlight.ies", None),
    ("full_sphere.ies", None),
    ("sideways.ies", None),
    ("tilt_external.ies", None),
    ("tilt_include.ies", None),
    ("type_a.ies", None),
    ("type_b_flood.ies", None),
    ("type_b_quarter.ies", None),
    ("uplight.ies", None),
    // 512 bytes of a byte ramp with no TILT= line: the error is at end of file, after
    // its 2 line feeds and 2 carriage returns (none adjacent) on line 5.
    ("broken_binary.ies", Some(5)),
    ("broken_empty.ies", Some(1)),
    ("broken_garbage.ies", Some(9)),
    ("broken_huge_count.ies", Some(5)),
    ("broken_last_angle.ies", Some(8)),
    ("broken_more.ies", Some(2)),
    ("broken_nan.ies", Some(9)),
    // Three header lines and no TILT=: the end of file is on line 4.
    ("broken_no_tilt.ies", Some(4)),
    ("broken_nonmonotonic.ies", Some(7)),
    // The tilt block promises 3 angles; the third read is the lamp count on line 9.
    ("broken_tilt.ies", Some(9)),
    ("broken_truncated.ies", Some(22)),
    ("broken_type.ies", Some(5)),
    ("broken_zero_count.ies", Some(5)),
];

#[test]
fn every_corpus_file_parses_or_fails_on_the_expected_line() {
    let mut listed: Vec<&str> = CORPUS.iter().map(|(name, _)| *name).collect();
    listed.sort_unstable();
    let mut present: Vec<String> = std::fs::read_dir(corpus_path(""))
        .expect("corpus/ies exists")
        .filter_map(|entry| entry.ok()?.file_name().into_string().ok())
        .filter(|name| name.ends_with(".ies"))
        .collect();
    present.sort_unstable();
    assert_eq!(
        listed, present,
        "every .ies file in corpus/ies is listed here"
    );

    for &(name, expected_line) in CORPUS {
        match (parse(&read(name)), expected_line) {
            (Ok(_), None) => {}
            (Err(error), Some(line)) => {
                assert_eq!(error.line, line, "{name}: {error}");
                assert!(error.message.starts_with("expected"), "{name}: {error}");
            }
            (Ok(_), Some(line)) => panic!("{name} parsed, expected an error on line {line}"),
            (Err(error), None) => panic!("{name} failed: {error}"),
        }
    }
}

fn error_of(name: &str) -> IesError {
    parse(&read(name)).expect_err(name)
}

#[test]
fn errors_say_what_was_expected_and_where() {
    let truncated = error_of("broken_truncated.ies");
    assert_eq!(
        truncated.message,
        "expected 91 candela values (1 horizontal × 91 vertical angles), found 30 numbers before end of file"
    );
    // Right after the last number on the 108-byte line.
    assert_eq!(truncated.column, 109);

    let cases = [
        ("broken_zero_count.ies", 10, "number of vertical angles"),
        (
            "broken_nonmonotonic.ies",
            6,
            "increasing order, found 5 after 10",
        ),
        ("broken_garbage.ies", 5, "found `abc`"),
        ("broken_nan.ies", 5, "finite number"),
        ("broken_type.ies", 14, "photometric type"),
        ("broken_last_angle.ies", 3, "found 45"),
        (
            "broken_huge_count.ies",
            17,
            "at most 10000000 candela values",
        ),
        ("broken_more.ies", 1, "[MORE]"),
        ("broken_tilt.ies", 1, "tilt angles in increasing order"),
        ("broken_no_tilt.ies", 1, "TILT="),
    ];
    for (name, column, fragment) in cases {
        let error = error_of(name);
        assert_eq!(error.column, column, "{name}: {error}");
        assert!(error.message.contains(fragment), "{name}: {error}");
    }
}

#[test]
fn downlight_cos4_peak_aim_beam_and_power() {
    // I(V) = 1000 cos^4 V for V in [0, 90], stored as 500 cos^4 V with multiplier 2.
    let profile = load("downlight.ies");
    assert_eq!(profile.header.version, Version::Lm63_2002);
    assert_eq!(
        profile.horizontal_symmetry(),
        HorizontalSymmetry::Rotational
    );
    let peak = profile.peak();
    assert_eq!(
        (peak.candela, peak.vertical_angle, peak.angle_from_nadir),
        (1000.0, 0.0, 0.0)
    );
    let aim = profile.aim();
    assert_eq!(aim.aim, Aim::Down);
    assert_eq!(aim.downward_fraction, 1.0);

    // Half the peak where cos^4 V = 1/2.
    let expected_beam = 2.0 * 0.5_f64.powf(0.25).acos().to_degrees();
    let beam = profile.beam_angle().expect("a beam");
    // Linear interpolation on a 1 degree grid moves each crossing by < 0.001 degrees
    // (|f''| h^2 / 8 / |f'| with f'' = 0.49, f' = -1.29 per radian^2 and radian there).
    assert!(
        (beam - expected_beam).abs() < 0.005,
        "{beam} vs {expected_beam}"
    );

    // 2 pi * 1000 * integral of cos^4 sin over [0, pi/2] = 2 pi 1000 / 5.
    let expected_power = 2.0 * PI * 1000.0 / 5.0;
    // Every rule here is second order: the interpolant's own error (1.0e-4 relative per
    // mpmath) plus the rule's, both below h^2 = 3.05e-4 (h = 1 degree in radians).
    for method in PowerMethod::ALL {
        assert_close(
            profile.power(method),
            expected_power,
            3.05e-4,
            method.name(),
        );
    }
    let estimate = profile.power_estimate();
    assert_eq!(estimate.method, PowerMethod::Exact);
    assert!(estimate.relative_error < 1e-12, "{estimate:?}");
}

#[test]
fn uplight_cos2_points_up() {
    // I(V) = 800 cos^2 V for V in [90, 180], with all four quadrants written out.
    let profile = load("uplight.ies");
    assert_eq!(profile.header.version, Version::Lm63_1995);
    assert_eq!(profile.horizontal_symmetry(), HorizontalSymmetry::None);
    let aim = profile.aim();
    assert_eq!(aim.aim, Aim::Up);
    assert_eq!(aim.downward_fraction, 0.0);
    assert_eq!(
        (
            aim.peak.candela,
            aim.peak.vertical_angle,
            aim.peak.horizontal_angle
        ),
        (800.0, 180.0, 0.0)
    );
    // cos^2 falls to 1/2 at 45 degrees from the zenith: a sample of the 5 degree grid.
    let beam = profile.beam_angle().expect("a beam");
    assert!((beam - 90.0).abs() < 1e-9, "{beam}");
    // 2 pi 800 / 3; on a 5 degree grid the interpolant is off by up to
    // h^2/8 * |f''| = 0.0019 * 2 relative at the peak, ~1/3 of that on average.
    assert_close(
        profile.power(PowerMethod::Exact),
        2.0 * PI * 800.0 / 3.0,
        2e-3,
        "power",
    );
}

#[test]
fn sideways_ring_is_sideways() {
    // I(V) = 1000 sin^6 V, stored as one quadrant, LM-63-1991.
    let profile = load("sideways.ies");
    assert_eq!(profile.header.version, Version::Lm63_1991);
    assert_eq!(profile.horizontal_symmetry(), HorizontalSymmetry::Quadrant);
    let aim = profile.aim();
    assert_eq!(aim.aim, Aim::Sideways);
    assert!((aim.downward_fraction - 0.5).abs() < 1e-12);
    // sin^6 V = 1/2 at V = 90 -+ (90 - asin(2^(-1/6))).
    let expected_beam = 180.0 - 2.0 * 0.5_f64.powf(1.0 / 6.0).asin().to_degrees();
    let beam = profile.beam_angle().expect("a beam");
    assert!(
        (beam - expected_beam).abs() < 0.05,
        "{beam} vs {expected_beam}"
    );
    // 2 pi 1000 * integral of sin^7 over [0, pi] = 2 pi 1000 * 32/35.
    let expected = 2.0 * PI * 1000.0 * 32.0 / 35.0;
    assert_close(profile.power(PowerMethod::Exact), expected, 1e-3, "power");
}

#[test]
fn isotropic_sphere_has_no_aim_and_no_beam() {
    let profile = load("full_sphere.ies");
    assert_eq!(profile.header.version, Version::Lm63_1986);
    assert_eq!(profile.header.free_text.len(), 2);
    assert_eq!(profile.horizontal_symmetry(), HorizontalSymmetry::Bilateral);
    let aim = profile.aim();
    assert_eq!(aim.aim, Aim::Ambiguous);
    assert!((aim.downward_fraction - 0.5).abs() < 1e-12);
    assert_eq!(profile.beam_angle(), None);
    // 100 cd over 4 pi sr; constant intensity is integrated exactly by the closed form,
    // the trapezoid in cos and Simpson's rule (not by the midpoint sum).
    for method in [
        PowerMethod::Exact,
        PowerMethod::TrapezoidCos,
        PowerMethod::AdaptiveSimpson,
    ] {
        assert_close(profile.power(method), 400.0 * PI, 1e-14, method.name());
    }
    assert_close(
        profile.power(PowerMethod::Simpson),
        400.0 * PI,
        1e-3,
        "Simpson",
    );
    // The midpoint sum of sin over 45 degree cells: 2 * (pi/4) (sin 22.5 + sin 67.5) * 2.
    let midpoint = 100.0
        * 2.0
        * PI
        * (PI / 4.0)
        * 2.0
        * (22.5_f64.to_radians().sin() + 67.5_f64.to_radians().sin());
    assert_close(
        profile.power(PowerMethod::PatchMidpoint),
        midpoint,
        1e-14,
        "midpoint",
    );
}

#[test]
fn asymmetric_lobe_peak_and_2019_fields() {
    let profile = load("asymmetric.ies");
    let header = &profile.header;
    assert_eq!(header.version, Version::Lm63_2019);
    assert_eq!(header.lumens_per_lamp, LampLumens::Absolute);
    assert!(header.missing_required_keywords().is_empty());
    let other = header.keyword("OTHER").expect("[OTHER]");
    assert_eq!(
        other.value,
        "a tilted lobe on an isotropic base,\ncontinued on a second line"
    );
    // File generation type 1.1 is not a photometric factor.
    assert_eq!(header.candela_scale(), 1.0);
    let peak = profile.peak();
    assert_eq!(
        (peak.candela, peak.vertical_angle, peak.horizontal_angle),
        (1000.0, 30.0, 120.0)
    );
    assert_eq!(profile.aim().aim, Aim::Down);
    // 100 cd over 4 pi plus 900 cos^8 over the hemisphere around the lobe axis (2 pi / 9):
    // 600 pi. The 10 x 30 degree grid resolves the narrow lobe only roughly.
    assert_close(profile.power(PowerMethod::Exact), 600.0 * PI, 0.05, "power");
    // The lobe falls to half (cos^8 = 4/9) 24.3 degrees either side of its axis.
    let beam = profile.beam_angle().expect("a beam");
    let expected = 2.0 * (4.0_f64 / 9.0).powf(1.0 / 8.0).acos().to_degrees();
    assert!((beam - expected).abs() < 4.0, "{beam} vs {expected}");
}

#[test]
fn type_b_and_a_lobes() {
    // I = 1000 (cos V cos H)^2. Type B: a cos^2 lobe around nadir, power 2 pi 1000 / 3.
    let flood = load("type_b_flood.ies");
    assert_eq!(flood.photometric_type(), PhotometricType::B);
    assert_eq!(flood.horizontal_symmetry(), HorizontalSymmetry::Hemisphere);
    let aim = flood.aim();
    assert_eq!(aim.aim, Aim::Down);
    assert_eq!(aim.peak.angle_from_nadir, 0.0);
    assert_eq!(aim.downward_fraction, 1.0);
    // cos^2 V = 1/2 at V = 45, a grid sample.
    let beam = flood.beam_angle().expect("a beam");
    assert!((beam - 90.0).abs() < 1e-9, "{beam}");
    let power = flood.power(PowerMethod::Exact);
    // Bilinear interpolation on 5 x 10 degree cells: about h^2/8 |f''| ~ 1% at the peak.
    assert_close(power, 2.0 * PI * 1000.0 / 3.0, 1e-2, "type B power");

    // One quarter of the same grid, mirrored in H and V: the same interpolant.
    let quarter = load("type_b_quarter.ies");
    assert_eq!(quarter.horizontal_symmetry(), HorizontalSymmetry::Lateral);
    assert!(quarter.vertical_is_mirrored());
    assert_close(quarter.power(PowerMethod::Exact), power, 1e-13, "quarter");
    assert_eq!(quarter.beam_angle(), flood.beam_angle());

    // Type A: the lobe points at photometric horizontal; same integrand, same power.
    let automotive = load("type_a.ies");
    assert_eq!(automotive.photometric_type(), PhotometricType::A);
    let aim = automotive.aim();
    assert_eq!(aim.aim, Aim::Sideways);
    assert_eq!(aim.peak.angle_from_nadir, 90.0);
    assert_close(automotive.power(PowerMethod::Exact), power, 1e-13, "type A");
}

#[test]
fn tilt_forms() {
    let included = load("tilt_include.ies");
    let Tilt::Included(data) = &included.header.tilt else {
        panic!("expected an included tilt, got {:?}", included.header.tilt);
    };
    assert_eq!(data.lamp_to_luminaire_geometry, 1);
    assert_eq!(data.angles, [0.0, 15.0, 30.0, 45.0, 60.0, 75.0, 90.0]);
    assert_eq!(data.factors, [1.0, 0.98, 0.95, 0.9, 0.85, 0.8, 0.7]);

    let recorded = load("tilt_external.ies");
    assert_eq!(
        recorded.header.tilt,
        Tilt::External {
            file: "lamp_tilt.dat".to_owned(),
            resolved: None,
            load: TiltLoad::NotAttempted
        }
    );

    let path = corpus_path("tilt_external.ies");
    let loaded =
        parse_with_loader(&read("tilt_external.ies"), &path, |p| std::fs::read(p)).expect("parses");
    let Tilt::External { resolved, load, .. } = &loaded.header.tilt else {
        panic!("expected an external tilt");
    };
    assert_eq!(
        resolved.as_deref(),
        Some(corpus_path("lamp_tilt.dat").as_path())
    );
    let TiltLoad::Loaded(data) = load else {
        panic!("expected the tilt file to load, got {load:?}");
    };
    assert_eq!(data.lamp_to_luminaire_geometry, 2);
    assert_eq!(data.angles, [0.0, 30.0, 60.0, 90.0]);

    let missing = parse_with_loader(&read("tilt_external.ies"), &path, |p| {
        if p.ends_with("lamp_tilt.dat") {
            Err(std::io::Error::from(std::io::ErrorKind::NotFound))
        } else {
            std::fs::read(p)
        }
    })
    .expect("a missing tilt file does not fail the profile");
    let Tilt::External {
        load: TiltLoad::Failed(error),
        ..
    } = &missing.header.tilt
    else {
        panic!("expected a failed tilt load");
    };
    assert_eq!(error.line, 0);
    assert!(error.message.contains("lamp_tilt.dat"), "{error}");
}

#[test]
fn crlf_latin1_commas_split_numbers_and_trailing_data() {
    let profile = load("crlf_latin1.ies");
    assert_eq!(
        profile.header.keyword("MANUFAC").map(|k| k.value.as_str()),
        Some("Leuchten für Büros")
    );
    assert_eq!(profile.vertical_angles(), &[0.0, 30.0, 60.0, 90.0]);
    assert_eq!(profile.candela_column(0), &[100.0, 86.6, 50.0, 0.0]);
    assert_eq!(profile.header.input_watts, 20.0);
    assert_eq!(profile.header.trailing_data, Some((15, 1)));
}

#[test]
fn exact_and_adaptive_power_match_mpmath() {
    let names = [
        "downlight.ies",
        "uplight.ies",
        "sideways.ies",
        "asymmetric.ies",
        "type_b_flood.ies",
        "type_b_quarter.ies",
        "type_a.ies",
        "full_sphere.ies",
    ];
    let profiles: Vec<IesProfile> = names.iter().map(|n| load(n)).collect();
    let references = match ies_reference::mpmath_powers(&profiles.iter().collect::<Vec<_>>()) {
        Ok(references) => references,
        Err(reason) => {
            eprintln!("skipping the mpmath cross-check: {reason}");
            return;
        }
    };
    for ((name, profile), reference) in names.iter().zip(&profiles).zip(references) {
        for method in [PowerMethod::Exact, PowerMethod::AdaptiveSimpson] {
            let what = format!("{name} {}", method.name());
            assert_close(profile.power(method), reference, 1e-13, &what);
        }
        // The fixed rules converge to the same interpolant integral.
        for method in [PowerMethod::TrapezoidCos, PowerMethod::Simpson] {
            let what = format!("{name} {}", method.name());
            assert_close(profile.power(method), reference, 1e-2, &what);
        }
    }
}

#[test]
fn extreme_candela_values_do_not_overflow_or_vanish() {
    let text = |values: &str| {
        format!("IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 3 1 1 2 0 0 0\n1 1 0\n0 45 90\n0\n{values}\n")
    };
    let huge = parse(text("1e308 1e308 1e308").as_bytes()).expect("finite values parse");
    // 1e308 over the lower hemisphere (2 pi sr) exceeds f64::MAX: infinite, not NaN.
    assert_eq!(huge.power(PowerMethod::Exact), f64::INFINITY);
    assert_eq!(huge.aim().aim, Aim::Down);
    let big = parse(text("1e300 1e300 1e300").as_bytes()).expect("parses");
    assert_close(
        big.power(PowerMethod::Exact),
        2.0 * PI * 1e300,
        1e-14,
        "1e300",
    );
    let tiny = parse(text("5e-324 5e-324 5e-324").as_bytes()).expect("parses");
    assert!(tiny.power(PowerMethod::Exact) > 0.0);
    assert_eq!(tiny.aim().aim, Aim::Down);
    let dark = parse(text("0 0 0").as_bytes()).expect("parses");
    assert_eq!(dark.power(PowerMethod::Exact), 0.0);
    assert_eq!(dark.aim().aim, Aim::Dark);
    assert_eq!(dark.beam_angle(), None);
}

#[test]
fn cache_reads_each_path_once_across_threads() {
    let cache = Arc::new(IesCache::new());
    let reads = Arc::new(AtomicUsize::new(0));
    let threads: Vec<_> = (0..8)
        .map(|i| {
            let (cache, reads) = (Arc::clone(&cache), Arc::clone(&reads));
            std::thread::spawn(move || {
                let name = if i % 2 == 0 {
                    "downlight.ies"
                } else {
                    "uplight.ies"
                };
                cache.get_or_load(&corpus_path(name), |p| {
                    reads.fetch_add(1, Ordering::SeqCst);
                    std::fs::read(p)
                })
            })
        })
        .collect();
    let results: Vec<_> = threads
        .into_iter()
        .map(|t| t.join().expect("no panic"))
        .collect();
    assert_eq!(reads.load(Ordering::SeqCst), 2);
    assert_eq!(cache.len(), 2);
    assert!(Arc::ptr_eq(&results[0], &results[2]));
    assert!(results.iter().all(|r| r.is_ok()));

    let missing = corpus_path("no_such_file.ies");
    let first = cache.get_or_load(&missing, |p| std::fs::read(p));
    let second = cache.get_or_load(&missing, |_| panic!("cached: not read again"));
    let error = first.as_ref().as_ref().expect_err("unreadable");
    assert_eq!(error.line, 0);
    assert!(Arc::ptr_eq(&first, &second));
}

/// xorshift64*: deterministic pseudo-random numbers without a dependency.
struct Random(u64);

impl Random {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    fn below(&mut self, bound: usize) -> usize {
        (self.next() % bound.max(1) as u64) as usize
    }
}

fn mutate(input: &[u8], random: &mut Random) -> Vec<u8> {
    const BYTES: &[u8] = b"0123456789.-+eE \n\r,[]TILT=NONEINCLUDE\xff\x00";
    const TOKENS: &[&str] = &[
        "1e308",
        "-1",
        "0",
        "nan",
        "inf",
        "99999",
        "100000",
        "1e-320",
        "-90",
        "360",
        "3",
        "\r\n",
        "TILT=INCLUDE\n",
        "[MORE]",
        "1.5.5",
    ];
    let mut bytes = input.to_vec();
    for _ in 0..1 + random.below(4) {
        let at = random.below(bytes.len() + 1);
        match random.below(6) {
            0 if !bytes.is_empty() => {
                let i = at.min(bytes.len() - 1);
                bytes[i] ^= 1 << random.below(8);
            }
            1 => bytes.insert(at, BYTES[random.below(BYTES.len())]),
            2 => {
                let end = (at + random.below(16)).min(bytes.len());
                bytes.drain(at..end);
            }
            3 => bytes.truncate(at),
            4 => {
                let end = (at + random.below(32)).min(bytes.len());
                let copy = bytes[at..end].to_vec();
                let to = random.below(bytes.len() + 1);
                bytes.splice(to..to, copy);
            }
            _ => {
                let token = TOKENS[random.below(TOKENS.len())].as_bytes();
                let end = (at + random.below(8)).min(bytes.len());
                bytes.splice(at..end, token.iter().copied());
            }
        }
    }
    bytes
}

#[test]
fn mutated_inputs_never_panic() {
    let seeds: Vec<Vec<u8>> = CORPUS.iter().map(|(name, _)| read(name)).collect();
    let mut random = Random(0x05EE_D1E5_u64);
    let (mut parsed, mut failed) = (0, 0);
    for case in 0..4000 {
        let input = mutate(&seeds[case % seeds.len()], &mut random);
        match parse(&input) {
            Ok(profile) => {
                parsed += 1;
                let aim = profile.aim();
                assert!(!aim.downward_fraction.is_nan(), "case {case}");
                let beam = profile.beam_angle();
                assert!(
                    beam.is_none_or(|b| (0.0..=360.0).contains(&b)),
                    "case {case}: beam {beam:?} for {:?} {:?} {:?}",
                    profile.vertical_angles(),
                    profile.horizontal_angles(),
                    profile.candela_column(0)
                );
                for method in PowerMethod::ALL {
                    assert!(!profile.power(method).is_nan(), "case {case}");
                }
                assert!(!profile.power_estimate().relative_error.is_nan());
            }
            Err(error) => {
                failed += 1;
                assert!(!error.message.is_empty(), "case {case}");
            }
        }
    }
    // Both paths are exercised.
    assert!(
        parsed > 100 && failed > 100,
        "parsed {parsed}, failed {failed}"
    );
}
