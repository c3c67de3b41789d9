//! `chi2_quantile` against an independent reference, in relative error.
//!
//! ## The reference
//!
//! `χ²_k(p)` is the `x` with `P(k/2, x/2) = p`, `P` the regularised lower
//! incomplete gamma function. The reference evaluates `P` (or its complement
//! `Q = 1 − P` in the upper tail) in double-double arithmetic (~106 bits,
//! about 32 digits; [`Dd`] below), from formulas that share nothing with
//! statrs' continued fractions and Lanczos `ln Γ`:
//!
//! * even `k = 2m`: the Poisson sum `Q(m, y) = e^{−y}·Σ_{j<m} y^j/j!`
//!   (`k = 2` is `Q = e^{−y}`, whose quantile `−2·ln(1 − p)` is checked too);
//! * odd `k`: the series `P(a, y) = y^a e^{−y}/Γ(a+1)·Σ_{n≥0} y^n/((a+1)…(a+n))`
//!   with `Γ(a+1)` of the half-integer `a` in closed form (`k = 1`:
//!   `P(½, y) = erf(√y)`, so this is `(√2·erf⁻¹(p))²` without an `erf⁻¹`).
//!
//! The quantile is then found by bisection on the bit patterns of positive
//! doubles (monotone in the value), 64 steps to the pair of adjacent doubles
//! that brackets the exact quantile: the reference is correct to one ulp
//! (relative 2.2·10⁻¹⁶), the double-double `P` being exact far beyond that
//! (its own error, ~10⁻³⁰ absolute, moves the quantile by less than 10⁻¹⁷
//! relative even where `Q` is 10⁻¹²).
//!
//! ## The tolerance
//!
//! `chi2_quantile` refines statrs' answer by Newton steps on statrs' own
//! `cdf`/`sf`, so it is as accurate as those are, times the condition number
//! `κ = |d ln x / d ln F| = F/(x·f(x))` (`f` the density) of the quantile.
//! statrs computes `P` and `Q` as `exp(a ln y − y − ln Γ(a))` times a series
//! or continued fraction summed to a relative 1e−15: the exponent, of
//! magnitude up to ~60 on this grid, carries an absolute rounding error of a
//! few `60·ε`, so `F` has a relative error up to ~3·10⁻¹⁴. In the lower tail
//! `F ∝ x^{k/2}` gives `κ → 2/k ≤ 2`; in the upper tail (on `Q`) `κ ≈ 2/x`
//! is small; in between it stays below 3. So `|δx/x| ≲ 3 · 3·10⁻¹⁴ ≈ 10⁻¹³`,
//! plus one ulp of the reference: the tolerance is [`REL_TOL`] `= 2·10⁻¹³`,
//! twice that bound. (Measured: at most 5.6·10⁻¹⁵, at `k = 1, p ≈ 5.6·10⁻⁸`.
//! The old refinement, which gave up where it should have halved its step,
//! missed by a factor of 600 at `k = 1, p = 10⁻⁶`, and of 6·10¹⁴ at 10⁻¹².)

use naps_geometry::chi2_quantile;

/// Relative tolerance on the quantile (see the module docs).
const REL_TOL: f64 = 2e-13;

// ------------------------------------------------------------ double-double

/// An unevaluated sum `hi + lo` with `|lo| ≤ ½ ulp(hi)` (Dekker, Knuth).
#[derive(Debug, Clone, Copy)]
struct Dd {
    hi: f64,
    lo: f64,
}

fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

fn quick_two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    (s, b - (s - a))
}

impl Dd {
    const fn new(x: f64) -> Self {
        Dd { hi: x, lo: 0.0 }
    }
    fn norm(hi: f64, lo: f64) -> Self {
        let (hi, lo) = quick_two_sum(hi, lo);
        Dd { hi, lo }
    }
    fn add(self, b: Dd) -> Dd {
        let (s, e) = two_sum(self.hi, b.hi);
        let (t, f) = two_sum(self.lo, b.lo);
        let (s, e) = quick_two_sum(s, e + t);
        Dd::norm(s, e + f)
    }
    fn neg(self) -> Dd {
        Dd { hi: -self.hi, lo: -self.lo }
    }
    fn sub(self, b: Dd) -> Dd {
        self.add(b.neg())
    }
    fn mul(self, b: Dd) -> Dd {
        let p = self.hi * b.hi;
        let e = self.hi.mul_add(b.hi, -p);
        Dd::norm(p, e + (self.hi * b.lo + self.lo * b.hi))
    }
    fn div(self, b: Dd) -> Dd {
        let q1 = self.hi / b.hi;
        let r = self.sub(b.mul(Dd::new(q1)));
        let q2 = r.hi / b.hi;
        let r = r.sub(b.mul(Dd::new(q2)));
        let q3 = r.hi / b.hi;
        Dd::norm(q1, q2).add(Dd::new(q3))
    }
    fn sqrt(self) -> Dd {
        // One Newton step from the double square root doubles its 53 bits.
        let s = Dd::new(self.hi.sqrt());
        s.add(self.sub(s.mul(s)).div(s.mul(Dd::new(2.0))))
    }
    /// `2^k · self`, exact.
    fn ldexp(self, k: i32) -> Dd {
        let f = 2f64.powi(k);
        Dd { hi: self.hi * f, lo: self.lo * f }
    }
    /// `e^self`: `self = k·ln 2 + r`, `e^r = (e^{r/1024})^{1024}` with the
    /// Taylor series of `e^{r/1024}` (`|r/1024| < 3.4·10⁻⁴`, 12 terms).
    fn exp(self) -> Dd {
        const LN2: Dd = Dd { hi: std::f64::consts::LN_2, lo: 2.319_046_813_846_299_6e-17 };
        let k = (self.hi / LN2.hi).round();
        let r = self.sub(LN2.mul(Dd::new(k))).ldexp(-10);
        let mut sum = Dd::new(1.0);
        let mut term = Dd::new(1.0);
        for n in 1..=12 {
            term = term.mul(r).div(Dd::new(f64::from(n)));
            sum = sum.add(term);
        }
        for _ in 0..10 {
            sum = sum.mul(sum);
        }
        sum.ldexp(k as i32)
    }
    fn to_f64(self) -> f64 {
        self.hi + self.lo
    }
}

const PI: Dd = Dd { hi: std::f64::consts::PI, lo: 1.224_646_799_147_353_2e-16 };

// --------------------------------------------------- the incomplete gamma

/// `y^a` for `a = k/2`.
fn half_power(y: Dd, k: usize) -> Dd {
    let mut p = Dd::new(1.0);
    for _ in 0..k / 2 {
        p = p.mul(y);
    }
    if k % 2 == 1 { p.mul(y.sqrt()) } else { p }
}

/// `Γ(a + 1)` for `a = k/2`: `m!` for `k = 2m`, `(m+½)(m−½)…(½)·√π` for `k = 2m + 1`.
fn gamma_a_plus_one(k: usize) -> Dd {
    let mut g = Dd::new(1.0);
    if k.is_multiple_of(2) {
        for j in 1..=k / 2 {
            g = g.mul(Dd::new(j as f64));
        }
        g
    } else {
        for j in 0..=k / 2 {
            g = g.mul(Dd::new(j as f64 + 0.5));
        }
        g.mul(PI.sqrt())
    }
}

/// `P(k/2, x/2)`, the χ²_k cdf at `x`, by the series (all terms positive).
fn lower_series(k: usize, x: f64) -> Dd {
    let a = Dd::new(k as f64 * 0.5);
    let y = Dd::new(x * 0.5); // exact: a power-of-two scaling
    let mut term = Dd::new(1.0);
    let mut sum = Dd::new(1.0);
    let mut n = 1.0;
    while n < 10_000.0 {
        term = term.mul(y).div(a.add(Dd::new(n)));
        sum = sum.add(term);
        if term.hi < 1e-34 * sum.hi {
            break;
        }
        n += 1.0;
    }
    half_power(y, k).mul(y.neg().exp()).div(gamma_a_plus_one(k)).mul(sum)
}

/// `Q(m, x/2)` for even `k = 2m`, the χ²_k survival function, by the Poisson sum.
fn upper_poisson(k: usize, x: f64) -> Dd {
    let y = Dd::new(x * 0.5);
    let mut term = Dd::new(1.0);
    let mut sum = Dd::new(1.0);
    for j in 1..k / 2 {
        term = term.mul(y).div(Dd::new(j as f64));
        sum = sum.add(term);
    }
    y.neg().exp().mul(sum)
}

/// The reference cdf (lower) or survival function (upper) of χ²_k at `x`.
fn reference_tail(k: usize, x: f64, upper: bool) -> Dd {
    match (k.is_multiple_of(2), upper) {
        (true, true) => upper_poisson(k, x),
        (true, false) => Dd::new(1.0).sub(upper_poisson(k, x)),
        (false, true) => Dd::new(1.0).sub(lower_series(k, x)),
        (false, false) => lower_series(k, x),
    }
}

/// The reference quantile: bisection on the bits of positive doubles for the
/// double `x` nearest the exact root of `F(x) = p` (lower half, `p ≤ ½`) or
/// `Q(x) = 1 − p` (upper half; `1 − p` is exact for `p ≥ ½`).
fn reference_quantile(k: usize, p: f64) -> f64 {
    let upper = p > 0.5;
    let target = if upper { Dd::new(1.0 - p) } else { Dd::new(p) };
    // g(x) > 0 iff x is beyond the quantile.
    let beyond = |x: f64| {
        let t = reference_tail(k, x, upper);
        let d = if upper { target.sub(t) } else { t.sub(target) };
        d.hi > 0.0
    };
    let (mut lo, mut hi) = (f64::MIN_POSITIVE.to_bits(), 400f64.to_bits());
    assert!(!beyond(f64::from_bits(lo)) && beyond(f64::from_bits(hi)), "bracket k={k} p={p}");
    while hi - lo > 1 {
        let mid = lo + (hi - lo) / 2;
        if beyond(f64::from_bits(mid)) { hi = mid } else { lo = mid }
    }
    // Of the two adjacent doubles, the one whose tail is nearer the target.
    let err = |b: u64| reference_tail(k, f64::from_bits(b), upper).sub(target).to_f64().abs();
    f64::from_bits(if err(lo) <= err(hi) { lo } else { hi })
}

fn rel_err(got: f64, want: f64) -> f64 {
    ((got - want) / want).abs()
}

/// `p` from 1e−12 to ½, four per decade, and `1 − q` for the same `q`.
fn grid() -> Vec<f64> {
    let lower: Vec<f64> = (0..=46).map(|i| 10f64.powf(-12.0 + 0.25 * f64::from(i))).filter(|&p| p <= 0.5).collect();
    let mut all = lower.clone();
    all.push(0.5);
    all.extend(lower.iter().map(|q| 1.0 - q));
    all
}

// ------------------------------------------------- the reference, checked

#[test]
fn reference_agrees_with_itself_and_known_values() {
    // Series and Poisson sum are independent formulas: P + Q = 1 for even k.
    for k in [2, 4, 6, 8, 10] {
        for x in [1e-6, 0.3, 2.0, 9.0, 30.0, 80.0] {
            let total = lower_series(k, x).add(upper_poisson(k, x));
            assert!((total.to_f64() - 1.0).abs() < 1e-28 || total.sub(Dd::new(1.0)).to_f64().abs() < 1e-28);
        }
    }
    // k = 2: the closed form −2·ln(1 − p), to a few ulps (ln_1p is within 1 ulp).
    for p in grid() {
        let closed = -2.0 * (-p).ln_1p();
        assert!(rel_err(reference_quantile(2, p), closed) < 4.0 * f64::EPSILON, "p = {p}");
    }
    // Published values (Abramowitz & Stegun 26.8; 1.959963984540054² for k = 1).
    for (k, p, want) in [
        (1, 0.95, 3.841_458_820_694_124),
        (1, 0.5, 0.454_936_423_119_572_7),
        (3, 0.95, 7.814_727_903_251_178),
        (5, 0.99, 15.086_272_469_388_99),
    ] {
        let got = reference_quantile(k, p);
        assert!(rel_err(got, want) < 1e-14, "k={k} p={p}: {got} vs {want}");
    }
}

// ------------------------------------------------------ chi2_quantile itself

#[test]
fn chi2_quantile_matches_the_reference_in_relative_error() {
    let mut worst = (0.0, 0, 0.0);
    for k in 1..=10 {
        for p in grid() {
            let got = chi2_quantile(k, p).unwrap();
            let want = reference_quantile(k, p);
            let e = rel_err(got, want);
            if e > worst.0 {
                worst = (e, k, p);
            }
            assert!(e <= REL_TOL, "χ²_{k}({p:e}) = {got:e}, reference {want:e}: relative error {e:e}");
        }
    }
    eprintln!("worst relative error {:e} at k = {}, p = {:e}", worst.0, worst.1, worst.2);
}

#[test]
fn chi2_one_dof_far_lower_tail_regression() {
    // χ²₁(p) = (√2·erf⁻¹(p))² = (π/2)·p²·(1 + (π/6)·p² + O(p⁴)) for small p.
    // The refinement used to give up at 9.3e−10 for every p below ≈ 2.4e−5.
    for p in [1e-6, 1e-5, 2e-5, 1e-8, 1e-12] {
        let want = std::f64::consts::FRAC_PI_2 * p * p * (1.0 + std::f64::consts::PI / 6.0 * p * p);
        let got = chi2_quantile(1, p).unwrap();
        assert!(rel_err(got, want) < REL_TOL, "χ²₁({p:e}) = {got:e}, want {want:e}");
    }
    let got = chi2_quantile(1, 1e-6).unwrap();
    assert!(rel_err(got, 1.570_796_326_795_72e-12) < 1e-13, "{got:e}");
}
