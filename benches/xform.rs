//! Throughput of local and world transforms on typical light rigs.
//!
//! `cargo bench --bench xform` prints nanoseconds per prim for three stack shapes
//! (translate/rotateXYZ/scale, a pivot stack, a single matrix), each prim a child
//! of the previous one so the world product is exercised too.

use std::hint::black_box;
use std::time::Instant;

use glam::DMat4;
use luxlint::facts::xform::{local_transform, world_transform};
use luxlint::value::{Precision, Value};

const PRIMS: usize = 200_000;

/// A small deterministic stream of numbers in [-1, 1).
struct Stream(u64);

impl Stream {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }

    fn vector(&mut self, scale: f64, precision: Precision) -> Value {
        let v: Vec<f64> = (0..3)
            .map(|_| precision.round(self.next() * scale))
            .collect();
        Value::vector(v, precision).expect("three components")
    }
}

fn stack(shape: &str, stream: &mut Stream) -> (Vec<String>, Vec<(String, Value)>) {
    let names = |entries: &[&str]| entries.iter().map(|e| e.to_string()).collect();
    match shape {
        "trs" => (
            names(&["xformOp:translate", "xformOp:rotateXYZ", "xformOp:scale"]),
            vec![
                (
                    "xformOp:translate".into(),
                    stream.vector(500.0, Precision::Double),
                ),
                (
                    "xformOp:rotateXYZ".into(),
                    stream.vector(180.0, Precision::Float),
                ),
                ("xformOp:scale".into(), stream.vector(2.0, Precision::Float)),
            ],
        ),
        "pivot" => (
            names(&[
                "xformOp:translate",
                "xformOp:translate:pivot",
                "xformOp:rotateZXY",
                "!invert!xformOp:translate:pivot",
            ]),
            vec![
                (
                    "xformOp:translate".into(),
                    stream.vector(500.0, Precision::Double),
                ),
                (
                    "xformOp:translate:pivot".into(),
                    stream.vector(5.0, Precision::Float),
                ),
                (
                    "xformOp:rotateZXY".into(),
                    stream.vector(90.0, Precision::Float),
                ),
            ],
        ),
        _ => {
            let m: Vec<f64> = (0..16)
                .map(|i| if i % 5 == 0 { 1.0 } else { stream.next() * 0.1 })
                .collect();
            (
                names(&["xformOp:transform"]),
                vec![(
                    "xformOp:transform".into(),
                    Value::matrix(m).expect("sixteen entries"),
                )],
            )
        }
    }
}

fn main() {
    for shape in ["trs", "pivot", "matrix"] {
        let mut stream = Stream(7);
        let prims: Vec<_> = (0..PRIMS).map(|_| stack(shape, &mut stream)).collect();
        let start = Instant::now();
        let mut world = DMat4::IDENTITY;
        for (order, values) in &prims {
            let lookup = |name: &str| {
                values
                    .iter()
                    .find(|(attribute, _)| attribute == name)
                    .map(|(_, value)| value.clone())
            };
            let local = local_transform(order, lookup);
            world = world_transform(&local, world);
            // Keep the chain well scaled so it never overflows into inf.
            if !world.is_finite() || world.determinant().abs() > 1e12 {
                world = DMat4::IDENTITY;
            }
        }
        let elapsed = start.elapsed();
        black_box(world);
        println!(
            "{shape:>6}: {:.0} ns per prim ({PRIMS} prims, {:.1} ms)",
            elapsed.as_nanos() as f64 / PRIMS as f64,
            elapsed.as_secs_f64() * 1e3
        );
    }
}
