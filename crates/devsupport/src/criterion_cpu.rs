//! A criterion [`Measurement`] of the thread's CPU time (see `cpu_clock.rs`):
//! the benchmarks of the workspace use it unless `NAPS_BENCH_CLOCK=wall`.
//! Values are nanoseconds, printed like criterion's wall time.

use criterion::Throughput;
use criterion::measurement::{Measurement, ValueFormatter};

/// Thread CPU time, in nanoseconds.
pub struct ThreadCpu;

/// Formats nanoseconds as ns, µs, ms or s.
pub struct NanosFormatter;

impl ValueFormatter for NanosFormatter {
    fn scale_values(&self, typical: f64, values: &mut [f64]) -> &'static str {
        let (factor, unit) = if typical < 1e3 {
            (1.0, "ns")
        } else if typical < 1e6 {
            (1e-3, "µs")
        } else if typical < 1e9 {
            (1e-6, "ms")
        } else {
            (1e-9, "s")
        };
        for v in values.iter_mut() {
            *v *= factor;
        }
        unit
    }

    fn scale_throughputs(&self, _typical: f64, throughput: &Throughput, values: &mut [f64]) -> &'static str {
        let (n, unit) = match *throughput {
            Throughput::Bytes(n) | Throughput::BytesDecimal(n) => (n as f64, "B/s"),
            Throughput::Elements(n) => (n as f64, "elem/s"),
            _ => (1.0, "iter/s"),
        };
        for v in values.iter_mut() {
            *v = n * 1e9 / *v;
        }
        unit
    }

    fn scale_for_machines(&self, _values: &mut [f64]) -> &'static str {
        "ns"
    }
}

impl Measurement for ThreadCpu {
    type Intermediate = u64;
    type Value = u64;

    fn start(&self) -> u64 {
        crate::cpu_clock::thread_cpu_ns()
    }

    fn end(&self, start: u64) -> u64 {
        crate::cpu_clock::thread_cpu_ns().saturating_sub(start)
    }

    fn add(&self, a: &u64, b: &u64) -> u64 {
        a + b
    }

    fn zero(&self) -> u64 {
        0
    }

    fn to_f64(&self, v: &u64) -> f64 {
        *v as f64
    }

    fn formatter(&self) -> &dyn ValueFormatter {
        &NanosFormatter
    }
}

/// Runs the benchmark functions `targets` (each generic over the
/// measurement) with the clock of `NAPS_BENCH_CLOCK` and prints the summary.
/// (`use naps_devsupport::naps_bench_main;` in a bench with `harness = false`.)
#[macro_export]
macro_rules! naps_bench_main {
    ($($target:path),+ $(,)?) => {
        fn main() {
            eprintln!("timing with the {} clock (NAPS_BENCH_CLOCK=wall|cpu)", $crate::cpu_clock::clock_name());
            if $crate::cpu_clock::use_wall_clock() {
                let mut c = $crate::criterion::Criterion::default().configure_from_args();
                $($target(&mut c);)+
                c.final_summary();
            } else {
                let mut c = $crate::criterion::Criterion::default()
                    .with_measurement($crate::criterion_cpu::ThreadCpu)
                    .configure_from_args();
                $($target(&mut c);)+
                c.final_summary();
            }
        }
    };
}
