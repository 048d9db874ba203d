//! The roots of a sampled delay loop's characteristic polynomial, counted by the argument principle on its bordered determinant and located by bisection on the radius.
//!
//! A loop `x_(k+1) = Phi x_k + g1 u_(k-n-1) + g2 u_(k-n)`, `u_k = c . x_k` (a held sample
//! delayed by `n` whole periods and a fraction) has the characteristic polynomial
//!
//! `P(z) = det [[zI - Phi, -(g1 + z g2)], [-c', z^(n+1)]]`
//!
//! of degree `m + n + 1` (`m` states): the eigenvalues of the loop's explicit matrix on the state
//! and the delay line. `P` is never expanded into coefficients (those lose the digits that
//! separate slow poles crowded near `z = 1`, e.g. at 20 kHz): it is evaluated at a point by the LU
//! factorisation of the bordered matrix, after `Phi - I = Q H Q'` (Hessenberg, once per loop),
//! which costs `O(m^2)` per point and is backward stable: the value is exact for a matrix within
//! rounding of the loop's, whatever the delay line's length.
//!
//! The loop is given by `Delta = Phi - I` and `P` evaluated as `det [[(z - 1) I - Delta, ..]]`,
//! `z - 1` formed without cancellation on each path. The magnitudes compared along a path are
//! logarithms, so a long delay line (`|z|^(n+1)` far below f64's range inside the unit circle)
//! never underflows a count.
//!
//! A loop with no feedback (no state its sample reads is reached from a state its inputs drive,
//! through `Delta`'s nonzero entries) has `P(z) = z^(n+1) det(zI - Phi)`: its roots are taken
//! from `Phi`'s eigenvalues block by block (the strongly connected parts of `Delta`'s pattern),
//! so a vehicle that nothing acts on keeps its exact double root at `z = 1`. In one matrix,
//! rounding would split that double root by about the square root of the machine precision
//! (1e-8), which at 100 kHz is the whole of the free-flight window around `z = 1`.
//!
//! The number of roots inside a closed path is the winding of `P` along it over `2 pi`. `P` is
//! real, so the upper half of a path symmetric about the real axis carries half the winding. The
//! phase is sampled at `4 (degree) + 16` points (so the `z^(n+1)` factor turns by at most a
//! quarter turn between two) and every step whose phase change exceeds `pi / 4` is halved, down to
//! 1e-15 of the path, near a root close to the path; a root on the path leaves the count
//! undetermined (`None`). Cost: `O(degree)` evaluations of `O(m^2)` each per count.

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64 as C;

use crate::error::ModelError;

/// Most states a loop may have (its plant, held inputs and compensators).
pub const MAX_LOOP_STATES: usize = 32;
/// The largest phase change accepted between two samples of a path [rad].
const MAX_PHASE_STEP: f64 = std::f64::consts::FRAC_PI_4;
/// How many times a path step may be halved near a root.
const MAX_HALVINGS: usize = 56;

/// `P(z)` of one loop, ready for evaluation (see the module documentation).
#[derive(Debug, Clone)]
pub struct LoopPolynomial {
    /// States.
    m: usize,
    /// `n + 1`: the delay line's length plus one.
    n1: usize,
    /// `Q' g1`, `Q' g2` (divided by the border balance).
    a: Vec<f64>,
    b: Vec<f64>,
    /// The sampled output does not depend on the state: `P(z) = z^(n+1) det(zI - Phi)`.
    open: bool,
    /// The bordered matrix without its `z` terms: `-H`, the last row `-cq'`, zeros elsewhere.
    template: Vec<C>,
    /// `Delta = Phi - I` itself (for the eigenvalues of an open loop).
    delta: DMatrix<f64>,
}

/// A point of a path: `z` and `z - 1`, the second formed without cancellation.
#[derive(Debug, Clone, Copy)]
struct Point {
    z: C,
    zm1: C,
}

impl Point {
    /// `r e^(j t)`: `z - 1 = (r - 1) - 2 r sin^2(t / 2) + j r sin t`.
    fn on_circle(r: f64, t: f64) -> Self {
        let half = (0.5 * t).sin();
        Self {
            z: C::from_polar(r, t),
            zm1: C::new((r - 1.0) - 2.0 * r * half * half, r * t.sin()),
        }
    }

    /// `1 + rho e^(j t)`.
    fn near_one(rho: f64, t: f64) -> Self {
        let d = C::from_polar(rho, t);
        Self {
            z: C::new(1.0, 0.0) + d,
            zm1: d,
        }
    }
}

/// What a count found: the roots inside and the sample of the path where `|P|` was smallest
/// (its angle about the path's centre), a pointer to the root nearest the path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Count {
    /// Roots inside (`None`: a root lies on the path, to rounding).
    pub inside: Option<usize>,
    /// The angle [rad, 0..pi] of the sample with the smallest `|P|` (scaled on the circle).
    pub nearest_angle: f64,
}

impl LoopPolynomial {
    /// The polynomial of the loop `(Phi, g1, g2, c)` with `delay_periods` whole periods, given
    /// by `delta = Phi - I` (see the module documentation).
    pub fn new(
        delta: &DMatrix<f64>,
        g1: &DVector<f64>,
        g2: &DVector<f64>,
        c: &DVector<f64>,
        delay_periods: usize,
    ) -> Result<Self, ModelError> {
        let m = delta.nrows();
        if m == 0 || m > MAX_LOOP_STATES || delta.ncols() != m {
            return Err(ModelError::Numerical(format!(
                "a sampled loop of {m} states: expected 1 to {MAX_LOOP_STATES}"
            )));
        }
        if [g1.len(), g2.len(), c.len()].iter().any(|&l| l != m) {
            return Err(ModelError::Numerical(
                "the loop's input and output vectors do not match its states".to_owned(),
            ));
        }
        let finite = delta
            .iter()
            .chain(g1.iter())
            .chain(g2.iter())
            .chain(c.iter());
        if !finite.into_iter().all(|v| v.is_finite()) {
            return Err(ModelError::Numerical(
                "the sampled loop is not finite".to_owned(),
            ));
        }
        let (q, hm) = delta.clone().hessenberg().unpack();
        let mut h = vec![0.0; m * m];
        for i in 0..m {
            for j in 0..m {
                // Exact zeros below the subdiagonal.
                h[i * m + j] = if i > j + 1 { 0.0 } else { hm[(i, j)] };
            }
        }
        let qt = q.transpose();
        // Border balancing: the last row times alpha, the last column divided by it (the
        // determinant is unchanged) so that input and output vectors carry similar norms.
        let (gn, cn) = (g1.amax().max(g2.amax()), c.amax());
        let alpha = if gn > 0.0 && cn > 0.0 {
            (gn / cn).sqrt()
        } else {
            1.0
        };
        let a = (&qt * g1 / alpha).as_slice().to_vec();
        let b = (&qt * g2 / alpha).as_slice().to_vec();
        let cq = (&qt * c * alpha).as_slice().to_vec();
        let reach = reach_pattern(delta);
        // No feedback: no state the sample reads is reached from a state the inputs drive.
        let open = !(0..m)
            .any(|o| c[o] != 0.0 && (0..m).any(|s| (g1[s] != 0.0 || g2[s] != 0.0) && reach[o][s]));
        let n = m + 1;
        let mut template = vec![C::new(0.0, 0.0); n * n];
        for i in 0..m {
            for j in 0..m {
                template[i * n + j] = C::new(-h[i * m + j], 0.0);
            }
        }
        for j in 0..m {
            template[m * n + j] = C::new(-cq[j], 0.0);
        }
        Ok(Self {
            template,
            m,
            n1: delay_periods + 1,
            a,
            b,
            open,
            delta: delta.clone(),
        })
    }

    /// The degree, `m + n + 1`: the number of roots.
    pub fn degree(&self) -> usize {
        self.m + self.n1
    }

    /// Whether the loop is open (the sample does not depend on the state).
    pub fn is_open(&self) -> bool {
        self.open
    }

    /// `P(z)` itself (it overflows for `|z|^(n+1)` beyond f64; for checks on small loops).
    pub fn value(&self, z: C) -> C {
        let mut work = vec![C::new(0.0, 0.0); (self.m + 1) * (self.m + 1)];
        #[allow(clippy::cast_possible_truncation, clippy::cast_possible_wrap)]
        let zpow = z.powi(self.n1 as i32);
        let p = Point {
            z,
            zm1: z - C::new(1.0, 0.0),
        };
        self.bordered_det(p, zpow, C::new(1.0, 0.0), &mut work)
    }

    /// The eigenvalues of `Phi` (an open loop's roots apart from the delay line's `n + 1` at
    /// the origin), as `z - 1`: the eigenvalues of `Delta`, block by block. States that do not
    /// reach each other through `Delta`'s nonzero entries make it block triangular (the
    /// strongly connected components of its pattern, in any order), and each block's
    /// eigenvalues are found on their own: a vehicle that nothing acts on keeps its exact
    /// double root at `z = 1`, which rounding in the rest of the matrix would split by about
    /// the square root of the machine precision.
    pub fn phi_eigenvalues_minus_one(&self) -> Option<Vec<C>> {
        let m = self.m;
        let reach = reach_pattern(&self.delta);
        let mut placed = vec![false; m];
        let mut out = Vec::with_capacity(m);
        for i in 0..m {
            if placed[i] {
                continue;
            }
            let block: Vec<usize> = (0..m).filter(|&j| reach[i][j] && reach[j][i]).collect();
            for &j in &block {
                placed[j] = true;
            }
            let sub = DMatrix::from_fn(block.len(), block.len(), |a, b| {
                self.delta[(block[a], block[b])]
            });
            let schur = nalgebra::linalg::Schur::try_new(sub, f64::EPSILON, 10_000)?;
            out.extend(
                schur
                    .complex_eigenvalues()
                    .iter()
                    .map(|l| C::new(l.re, l.im)),
            );
        }
        Some(out)
    }

    /// The phase of `P(z)` and `ln |P(z) z^-(n+1)|` (comparable along one path), or `None`
    /// where `P(z)` is 0 or not finite.
    fn phase(&self, p: Point, work: &mut [C]) -> Option<(f64, f64)> {
        let (r, theta) = p.z.to_polar();
        #[allow(clippy::cast_precision_loss)]
        let n1 = self.n1 as f64;
        // (n+1) theta, reduced: the phase of z^(n+1).
        let turn = (n1 * theta).rem_euclid(std::f64::consts::TAU);
        let unit = C::from_polar(1.0, turn);
        let log_zpow = n1 * r.ln();
        let (value, shift) = if r >= 1.0 {
            // P(z) z^-(n+1): the last column divided by z^(n+1).
            let scale = if r == 1.0 { 1.0 } else { (-log_zpow).exp() };
            let w = C::from_polar(scale, -turn);
            (self.bordered_det(p, C::new(1.0, 0.0), w, work) * unit, 0.0)
        } else {
            // Where |z|^(n+1) underflows to 0 the feedback's part alone is left, which is then
            // the whole of P to rounding (an open loop, whose feedback part is 0, has its roots
            // from `phi_eigenvalues_minus_one` instead).
            let zpow = C::from_polar(log_zpow.exp(), turn);
            (
                self.bordered_det(p, zpow, C::new(1.0, 0.0), work),
                -log_zpow,
            )
        };
        let mag = value.norm();
        (mag > 0.0 && mag.is_finite()).then(|| (value.arg(), mag.ln() + shift))
    }

    /// `det [[(z - 1) I - H, -(a + z b) w], [-cq', zpow]]` by Gaussian elimination with partial
    /// pivoting; only rows `j`, `j + 1` and the last have entries in column `j`, so each column
    /// costs `O(m)`.
    fn bordered_det(&self, p: Point, zpow: C, w: C, work: &mut [C]) -> C {
        let m = self.m;
        let n = m + 1;
        let zero = C::new(0.0, 0.0);
        let z = p.z;
        work.copy_from_slice(&self.template);
        for i in 0..m {
            work[i * n + i] += p.zm1;
            work[i * n + m] = -(C::new(self.a[i], 0.0) + z * self.b[i]) * w;
        }
        work[m * n + m] = zpow;
        let mut det = C::new(1.0, 0.0);
        for j in 0..m {
            let mut p = j;
            let mut best = work[j * n + j].norm_sqr();
            if j + 1 < m {
                let v = work[(j + 1) * n + j].norm_sqr();
                if v > best {
                    p = j + 1;
                    best = v;
                }
            }
            if work[m * n + j].norm_sqr() > best {
                p = m;
                best = work[m * n + j].norm_sqr();
            }
            if best == 0.0 {
                return zero;
            }
            if p != j {
                // p > j: row j lies in the first part.
                let (upper, lower) = work.split_at_mut(p * n);
                upper[j * n + j..j * n + n].swap_with_slice(&mut lower[j..n]);
                det = -det;
            }
            let pivot = work[j * n + j];
            det *= pivot;
            let rows: [usize; 2] = [if j + 1 < m { j + 1 } else { m }, m];
            let count = if j + 1 < m { 2 } else { 1 };
            for &r in rows.iter().take(count) {
                // r > j: the pivot row lies before row r.
                let (upper, lower) = work.split_at_mut(r * n);
                let f = lower[j] / pivot;
                if f != zero {
                    let source = &upper[j * n + j + 1..j * n + n];
                    for (target, &v) in lower[j + 1..n].iter_mut().zip(source) {
                        *target -= f * v;
                    }
                }
                lower[j] = zero;
            }
        }
        det * work[m * n + m]
    }

    fn scratch(&self) -> Vec<C> {
        vec![C::new(0.0, 0.0); (self.m + 1) * (self.m + 1)]
    }

    /// The phase change of `P` along `path(s)` over the samples `grid` (increasing), each step
    /// halved while its phase change exceeds `MAX_PHASE_STEP`; also the `s` of the smallest
    /// magnitude seen. `None` when a sample hits a root.
    fn phase_change(
        &self,
        path: &dyn Fn(f64) -> Point,
        grid: &[f64],
        work: &mut [C],
        nearest: &mut (f64, f64),
    ) -> Option<f64> {
        let (&s0, rest) = grid.split_first()?;
        let mut total = 0.0;
        let (mut sa, (mut pa, ma)) = (s0, self.phase(path(s0), work)?);
        note(nearest, ma, s0);
        for &sb in rest {
            let (pb, mb) = self.phase(path(sb), work)?;
            note(nearest, mb, sb);
            total += self.segment(path, (sa, pa), (sb, pb), 0, work, nearest)?;
            (sa, pa) = (sb, pb);
        }
        Some(total)
    }

    /// Angles from `start` to pi: `4 (degree) + 16` even steps, and below the first step a
    /// geometric grid (ratio 1.25) down to `finest` above `start`, where the slow roots crowd
    /// (a loop's roots near `z = 1` sit at angles `w T`, one per physical frequency).
    fn circle_grid(&self, start: f64, finest: f64) -> Vec<f64> {
        use std::f64::consts::PI;
        let steps = 4 * self.degree() + 16;
        #[allow(clippy::cast_precision_loss)]
        let h = (PI - start) / steps as f64;
        let mut grid = vec![start];
        let mut g = finest.max(1e-15).min(0.5 * h);
        while g < h {
            grid.push(start + g);
            g *= 1.25;
        }
        for i in 1..=steps {
            #[allow(clippy::cast_precision_loss)]
            let t = if i == steps { PI } else { start + i as f64 * h };
            grid.push(t);
        }
        grid
    }

    fn segment(
        &self,
        path: &dyn Fn(f64) -> Point,
        (sa, pa): (f64, f64),
        (sb, pb): (f64, f64),
        depth: usize,
        work: &mut [C],
        nearest: &mut (f64, f64),
    ) -> Option<f64> {
        let d = wrap(pb - pa);
        if d.abs() <= MAX_PHASE_STEP {
            return Some(d);
        }
        if depth >= MAX_HALVINGS || (sb - sa).abs() <= 1e-15 * sa.abs().max(1.0) {
            return None;
        }
        let sm = 0.5 * (sa + sb);
        let (pm, mm) = self.phase(path(sm), work)?;
        note(nearest, mm, sm);
        let left = self.segment(path, (sa, pa), (sm, pm), depth + 1, work, nearest)?;
        let right = self.segment(path, (sm, pm), (sb, pb), depth + 1, work, nearest)?;
        Some(left + right)
    }

    /// The roots inside the circle `|z| = r`.
    pub fn count_in_circle(&self, r: f64) -> Count {
        let mut work = self.scratch();
        let mut nearest = (f64::INFINITY, 0.0);
        let path = |t: f64| Point::on_circle(r, t);
        let grid = self.circle_grid(0.0, 1e-9);
        let change = self.phase_change(&path, &grid, &mut work, &mut nearest);
        Count {
            inside: change.and_then(whole_turns),
            nearest_angle: nearest.1,
        }
    }

    /// The roots inside the unit circle indented outward around `z = 1` by a circle of radius
    /// `rho`: the roots inside the unit circle plus those within `rho` of `z = 1`.
    pub fn count_in_indented_unit_circle(&self, rho: f64) -> Option<usize> {
        self.count_in_indented_circle(1.0, rho)
    }

    /// The roots inside the circle `|z| = r` indented outward around `z = 1` by the circle
    /// `|z - 1| = rho` (which must cross it: `|r - 1| < rho`).
    fn count_in_indented_circle(&self, r: f64, rho: f64) -> Option<usize> {
        let mut work = self.scratch();
        let mut nearest = (f64::INFINITY, 0.0);
        // Where the indentation meets the circle.
        let cos0 = ((r * r + 1.0 - rho * rho) / (2.0 * r)).clamp(-1.0, 1.0);
        let theta0 = cos0.acos();
        let meet = C::from_polar(r, theta0) - C::new(1.0, 0.0);
        let phi0 = meet.arg();
        let arc = |t: f64| Point::near_one(rho, t);
        let circle = |t: f64| Point::on_circle(r, t);
        let arc_grid: Vec<f64> = (0..=16).map(|i| phi0 * f64::from(i) / 16.0).collect();
        let first = self.phase_change(&arc, &arc_grid, &mut work, &mut nearest)?;
        let grid = self.circle_grid(theta0, theta0.max(1e-12));
        let second = self.phase_change(&circle, &grid, &mut work, &mut nearest)?;
        whole_turns(first + second)
    }

    /// The roots within `rho` of `z = 1`.
    pub fn count_near_one(&self, rho: f64) -> Option<usize> {
        let mut work = self.scratch();
        let mut nearest = (f64::INFINITY, 0.0);
        let path = |t: f64| Point::near_one(rho, t);
        let grid: Vec<f64> = (0..=32)
            .map(|i| std::f64::consts::PI * f64::from(i) / 32.0)
            .collect();
        let change = self.phase_change(&path, &grid, &mut work, &mut nearest)?;
        whole_turns(change)
    }

    /// The largest root modulus, setting apart the roots within `rho` of `z = 1` (reported in
    /// `set_apart`), with the angle of that root: bisection on the radius to 1e-7 relative
    /// (circles indented around `z = 1` where they pass near the roots set apart), then Newton.
    pub fn dominant_root(&self, rho: f64) -> DominantRoot {
        let deg = self.degree();
        let set_apart = self.count_near_one(rho).unwrap_or(0).min(deg);
        let band = 2.0 * rho;
        // Whether every root but those set apart lies inside radius r.
        let inside = |r: f64| -> bool {
            if set_apart == 0 || r >= 1.0 + band {
                self.count_in_circle(r).inside == Some(deg)
            } else if r <= 1.0 - band {
                self.count_in_circle(r).inside == Some(deg - set_apart)
            } else {
                self.count_in_indented_circle(r, band) == Some(deg)
            }
        };
        let mut hi = 1.0 + 2.0 * band;
        let mut lo = 0.0;
        if !inside(hi) {
            lo = hi;
            hi *= 2.0;
            for _ in 0..60 {
                if inside(hi) {
                    break;
                }
                lo = hi;
                hi *= 2.0;
            }
        }
        // To 1e-7 of the radius, and of its distance from the unit circle (what sets the
        // growth rate: at 1 MHz a decay of 1 /s is 1e-6 of the radius).
        for _ in 0..100 {
            if hi - lo <= 1e-7 * hi.min((1.0 - hi).abs().max(1e-9)) {
                break;
            }
            let mid = 0.5 * (lo + hi);
            if inside(mid) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        // Steps near z = 1 hold the roots set apart: the angle search leaves them out.
        let skip = if set_apart > 0 { 4.0 * band } else { 0.0 };
        let angle = self
            .angle_between(lo, hi, skip)
            .unwrap_or_else(|| self.count_in_circle(hi).nearest_angle);
        // Newton on P from the bracketed root: the radius and angle to rounding.
        let start = C::from_polar(0.5 * (lo + hi), angle);
        let near_one = |z: C| set_apart > 0 && (z - 1.0).norm() <= band;
        let (radius, angle) = match self.newton(start) {
            Some(z)
                if z.norm() >= lo - 1e-3 * (hi - lo)
                    && z.norm() <= hi + 1e-3 * (hi - lo)
                    && !near_one(z) =>
            {
                (z.norm(), z.arg().abs())
            }
            _ => (hi, angle),
        };
        DominantRoot {
            radius,
            angle_rad: angle,
            set_apart,
        }
    }
}

impl LoopPolynomial {
    /// The phase change of `P` along the circle `r` between the angles `a` and `b`.
    fn arc_change(&self, r: f64, a: f64, b: f64, work: &mut [C]) -> Option<f64> {
        let path = |t: f64| Point::on_circle(r, t);
        let mut nearest = (f64::INFINITY, 0.0);
        let (pa, _) = self.phase(path(a), work)?;
        let (pb, _) = self.phase(path(b), work)?;
        self.segment(&path, (a, pa), (b, pb), 0, work, &mut nearest)
    }

    /// `P(z) z^-(n+1)` (the same roots away from 0, no overflow near the unit circle).
    fn scaled_value(&self, z: C, work: &mut [C]) -> C {
        #[allow(clippy::cast_possible_truncation, clippy::cast_possible_wrap)]
        let w = z.powi(-(self.n1 as i32));
        let p = Point {
            z,
            zm1: z - C::new(1.0, 0.0),
        };
        self.bordered_det(p, C::new(1.0, 0.0), w, work)
    }

    /// Newton's method on `P` from `z0` (derivative by central differences on the scale of
    /// the delay line's oscillation); `None` when it does not settle.
    fn newton(&self, z0: C) -> Option<C> {
        let mut work = self.scratch();
        let mut z = z0;
        #[allow(clippy::cast_precision_loss)]
        let h = 1e-7 / self.degree() as f64;
        for _ in 0..30 {
            let f = self.scaled_value(z, &mut work);
            let d = (self.scaled_value(z + h, &mut work) - self.scaled_value(z - h, &mut work))
                / (2.0 * h);
            let step = f / d;
            if !step.re.is_finite() || !step.im.is_finite() {
                return None;
            }
            z -= step;
            if step.norm() <= 1e-15 * z.norm().max(1e-300) {
                return Some(z);
            }
        }
        None
    }

    /// The angle of a root between the circles `lo < hi`: where the phase change along the
    /// outer circle exceeds the inner one's (by 2 pi across a root between them, pi at a real
    /// root), found step by step and then by bisection.
    fn angle_between(&self, lo: f64, hi: f64, skip: f64) -> Option<f64> {
        use std::f64::consts::PI;
        let mut work = self.scratch();
        let grid = self.circle_grid(0.0, 1e-9);
        let mut best: Option<(f64, f64, f64)> = None;
        for w in grid.windows(2).filter(|w| w[1] > skip) {
            let d = self.arc_change(hi, w[0], w[1], &mut work)?
                - self.arc_change(lo, w[0], w[1], &mut work)?;
            if best.is_none_or(|b| d > b.0) {
                best = Some((d, w[0], w[1]));
            }
        }
        let (d, mut a, mut b) = best?;
        if d < 0.5 * PI {
            return None;
        }
        if d < 1.5 * PI {
            // A real root: at an end of the half circle.
            return Some(if a == 0.0 { 0.0 } else { PI });
        }
        for _ in 0..60 {
            if b - a <= 1e-13 {
                break;
            }
            let mid = 0.5 * (a + b);
            let left =
                self.arc_change(hi, a, mid, &mut work)? - self.arc_change(lo, a, mid, &mut work)?;
            if left > PI {
                b = mid;
            } else {
                a = mid;
            }
        }
        Some(0.5 * (a + b))
    }
}

/// The root of largest modulus (see [`LoopPolynomial::dominant_root`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DominantRoot {
    /// Its modulus.
    pub radius: f64,
    /// Its angle [rad, 0..pi].
    pub angle_rad: f64,
    /// Roots within `rho` of `z = 1`, set apart.
    pub set_apart: usize,
}

/// `reach[i][j]`: state `j` acts on state `i` through `delta`'s nonzero entries, directly or
/// through others (every state reaches itself).
fn reach_pattern(delta: &DMatrix<f64>) -> Vec<Vec<bool>> {
    let m = delta.nrows();
    let mut reach = vec![vec![false; m]; m];
    for i in 0..m {
        for j in 0..m {
            reach[i][j] = i == j || delta[(i, j)] != 0.0;
        }
    }
    for k in 0..m {
        for i in 0..m {
            if reach[i][k] {
                for j in 0..m {
                    if reach[k][j] {
                        reach[i][j] = true;
                    }
                }
            }
        }
    }
    reach
}

fn note(nearest: &mut (f64, f64), magnitude: f64, s: f64) {
    if magnitude < nearest.0 {
        *nearest = (magnitude, s);
    }
}

/// The phase change of the upper half path in half turns, when it is one.
fn whole_turns(change: f64) -> Option<usize> {
    let turns = change / std::f64::consts::PI;
    let n = turns.round();
    ((turns - n).abs() < 0.25 && n >= 0.0).then(|| {
        // Bounded by the degree.
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let k = n as usize;
        k
    })
}

/// An angle difference brought to `(-pi, pi]`.
fn wrap(d: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let mut x = d.rem_euclid(TAU);
    if x > PI {
        x -= TAU;
    }
    x
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// A loop whose polynomial is known: `Phi` diagonal, `c = 0` gives `z^(n+1) prod (z - l_i)`.
    #[test]
    fn counts_the_roots_of_a_known_polynomial() {
        let phi = DMatrix::from_diagonal(&DVector::from_vec(vec![0.5, 0.9, 1.2, -0.3]));
        let zero = DVector::zeros(4);
        let delta = phi - DMatrix::identity(4, 4);
        let p = LoopPolynomial::new(&delta, &zero, &zero, &zero, 7).unwrap();
        assert_eq!(p.degree(), 12);
        assert_eq!(p.count_in_circle(1.0).inside, Some(11));
        // 0 eight times, 0.5 and -0.3 inside 0.7; 0 and -0.3 inside 0.4.
        assert_eq!(p.count_in_circle(0.7).inside, Some(10));
        assert_eq!(p.count_in_circle(0.4).inside, Some(9));
        let d = p.dominant_root(1e-9);
        assert!((d.radius - 1.2).abs() < 1e-9, "{d:?}");
        assert!(d.angle_rad.abs() < 1e-6);
    }

    /// A scalar loop `x+ = g2 u_(k-n)`, `u = c x` (`Phi = 0`, `g1 = 0`):
    /// `P(z) = z^(n+2) - z g2 c`, whose roots are 0 and the `(n+1)`-th roots of `g2 c`.
    #[test]
    fn a_delay_line_ring_has_the_modulus_of_its_gain_root() {
        let n = 40;
        let delta = DMatrix::from_element(1, 1, -1.0);
        let g1 = DVector::from_element(1, 0.0);
        let g2 = DVector::from_element(1, 1.0);
        for gain in [0.5_f64, 1.5] {
            let c = DVector::from_element(1, gain);
            let p = LoopPolynomial::new(&delta, &g1, &g2, &c, n).unwrap();
            #[allow(clippy::cast_precision_loss)]
            let expected = gain.powf(1.0 / (n + 1) as f64);
            let d = p.dominant_root(1e-12);
            assert!(
                (d.radius - expected).abs() < 1e-9,
                "{gain}: {d:?} vs {expected}"
            );
            let inside = p.count_in_circle(1.0).inside.unwrap();
            assert_eq!(inside, if gain < 1.0 { n + 2 } else { 1 });
        }
    }

    /// A feedback gain of 1e-30 behind 4000 periods: the roots' modulus `1e-30^(1/4001)`
    /// (0.983) is found though `|z|^4001` is far below f64's range on the circles the
    /// bisection tries (0.5^4001 = 1e-1205).
    #[test]
    fn a_long_delay_line_is_counted_without_underflow() {
        let n = 4000;
        let delta = DMatrix::from_element(1, 1, -1.0);
        let g1 = DVector::from_element(1, 0.0);
        let g2 = DVector::from_element(1, 1.0);
        let c = DVector::from_element(1, 1e-30);
        let p = LoopPolynomial::new(&delta, &g1, &g2, &c, n).unwrap();
        #[allow(clippy::cast_precision_loss)]
        let expected = 1e-30_f64.powf(1.0 / (n + 1) as f64);
        // Inside 0.5 only the root at the origin.
        assert_eq!(p.count_in_circle(0.5).inside, Some(1));
        let d = p.dominant_root(1e-12);
        assert!((d.radius - expected).abs() < 1e-9, "{d:?} vs {expected}");
    }

    /// Roots 1e-12 either side of the unit circle, given as `Phi - I`: counted apart (`Phi`
    /// itself would round both to 1).
    #[test]
    fn roots_a_hair_from_z_1_are_told_apart() {
        let delta = DMatrix::from_diagonal(&DVector::from_vec(vec![-2e-12, 3e-12]));
        let zero = DVector::zeros(2);
        let p = LoopPolynomial::new(&delta, &zero, &zero, &zero, 3).unwrap();
        // The delay line's 4 at the origin and 1 - 2e-12.
        assert_eq!(p.count_in_circle(1.0).inside, Some(5));
        assert_eq!(p.count_in_circle(1.0 + 2.5e-12).inside, Some(5));
        assert_eq!(p.count_in_circle(1.0 + 3.5e-12).inside, Some(6));
    }

    #[test]
    fn the_bordered_determinant_equals_the_expanded_polynomial() {
        // Phi 2x2, n = 2: P(z) = z^3 det(zI - Phi) - c adj(zI - Phi) (g1 + z g2).
        let phi = DMatrix::from_row_slice(2, 2, &[0.9, 0.2, -0.1, 0.8]);
        let g1 = DVector::from_vec(vec![0.3, -0.2]);
        let g2 = DVector::from_vec(vec![0.1, 0.4]);
        let c = DVector::from_vec(vec![0.7, 0.5]);
        let p = LoopPolynomial::new(&(phi - DMatrix::identity(2, 2)), &g1, &g2, &c, 2).unwrap();
        for z in [C::new(0.3, 0.4), C::new(-1.1, 0.2), C::new(2.0, -0.5)] {
            let (a, b, cc, d) = (z - 0.9, C::new(-0.2, 0.0), C::new(0.1, 0.0), z - 0.8);
            let det = a * d - b * cc;
            let g = [g1[0] + z * g2[0], g1[1] + z * g2[1]];
            // adj [[a, b], [cc, d]] = [[d, -b], [-cc, a]].
            let adj_g = [d * g[0] - b * g[1], -cc * g[0] + a * g[1]];
            let expected = z.powi(3) * det - (adj_g[0] * c[0] + adj_g[1] * c[1]);
            let got = p.value(z);
            assert!((got - expected).norm() < 1e-14 * expected.norm().max(1.0));
        }
    }
}
