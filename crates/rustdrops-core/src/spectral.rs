//! The exact linear solve of the stabilised semi-implicit (IMEX) Cahn–Hilliard step on one box,
//! and the per-mode factors of the exponential integrators ([`crate::integrate::etd`]) on the same basis.
//!
//! With x edges wrapped (period w) and y edges mirrored about the cell faces, the 5-point
//! Laplacian of a w x h box is diagonalised by an orthonormal real DFT basis in x and the
//! orthonormal DCT-II basis in y:
//!
//!   -lap e_{k,m} = lam_{k,m} e_{k,m},  lam = (2 - 2 cos(2 pi f_m / w)) + (2 - 2 cos(pi k / h)),
//!
//! f_m the frequency of x basis vector m. The step
//!
//!   (1 + dt M (S lam + kappa lam^2)) phi^{n+1} = R,
//!   R = phi^n + dt (M lap (mu_nl(phi^n) - S phi^n) - v_x d_x phi^n)
//!
//! is solved by transforming R, dividing by the divisor and transforming back: four dense
//! matrix products per box (precomputed tables, row-axpy loops that vectorise). The (0, 0) mode
//! has divisor 1, so the box mass is that of R (exact up to round-off).

// dense row-major kernels index equal-length slices by one counter on purpose (vectorised form)
#![allow(clippy::needless_range_loop)]

use std::f64::consts::PI;

/// |z| below which phi2 is summed from its Taylor series (the closed form cancels there).
const SERIES_BELOW: f64 = 1.0;

/// phi1(z) = (e^z - 1) / z, phi1(0) = 1; `exp_m1` keeps full relative accuracy down to z -> 0.
pub fn phi1(z: f64) -> f64 {
    if z == 0.0 {
        1.0
    } else {
        z.exp_m1() / z
    }
}

/// phi2(z) = (e^z - 1 - z) / z^2, phi2(0) = 1/2: Taylor series sum_k z^k / (k + 2)! (Horner,
/// 20 terms: the first neglected one is below 1e-21 relative) for |z| < 1, the closed form with
/// `exp_m1` above (it loses at most ~2 bits at |z| = 1).
pub fn phi2(z: f64) -> f64 {
    if z.abs() < SERIES_BELOW {
        // coefficients 1/(k+2)!, k = 0..19, summed from the highest
        let mut c = [0.0f64; 20];
        let mut f = 2.0; // 2!
        for (k, ck) in c.iter_mut().enumerate() {
            *ck = 1.0 / f;
            f *= (k + 3) as f64;
        }
        c.iter().rev().fold(0.0, |acc, &ck| acc * z + ck)
    } else {
        (z.exp_m1() - z) / (z * z)
    }
}

/// Transform tables and inverse divisors for one box size and one (dt, M, S, kappa).
#[derive(Debug, Clone)]
pub struct Spectral {
    pub w: usize,
    pub h: usize,
    /// qx[c * w + m]: x basis vector m at column c (orthonormal real DFT)
    qx: Vec<f64>,
    /// transpose of qx: qxt[m * w + c]
    qxt: Vec<f64>,
    /// qy[r * h + k]: y basis vector k at row r (orthonormal DCT-II)
    qy: Vec<f64>,
    /// transpose of qy
    qyt: Vec<f64>,
    /// inv[k * w + m] = 1 / (1 + dt M (S lam + kappa lam^2)) (empty for the exponential
    /// integrators)
    inv: Vec<f64>,
    /// Per-mode factors of the exponential integrators (empty for imex / imex2), see
    /// [`crate::integrate::etd`]: z = dt L, L = -M (kappa lam^2 + S lam); e^z, dt phi1(z), dt phi2(z).
    pub(crate) ez: Vec<f64>,
    pub(crate) q1: Vec<f64>,
    pub(crate) q2: Vec<f64>,
}

/// Orthonormal real DFT basis of length n (columns: constant, (cos, sin) pairs, Nyquist cosine
/// for even n) and the eigenvalue 2 - 2 cos(2 pi f / n) of -d_xx of each column.
pub fn dft_basis(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut q = vec![0.0; n * n];
    let mut lam = vec![0.0; n];
    let nf = n as f64;
    let mut col = 0;
    for c in 0..n {
        q[c * n] = 1.0 / nf.sqrt();
    }
    col += 1;
    let mut f = 1;
    while 2 * f < n {
        let a = (2.0 / nf).sqrt();
        for c in 0..n {
            let th = 2.0 * PI * (f * c % n) as f64 / nf;
            q[c * n + col] = a * th.cos();
            q[c * n + col + 1] = a * th.sin();
        }
        let l = 2.0 - 2.0 * (2.0 * PI * f as f64 / nf).cos();
        lam[col] = l;
        lam[col + 1] = l;
        col += 2;
        f += 1;
    }
    if n % 2 == 0 && n > 1 {
        for c in 0..n {
            q[c * n + col] = if c % 2 == 0 { 1.0 } else { -1.0 } / nf.sqrt();
        }
        lam[col] = 4.0;
        col += 1;
    }
    debug_assert_eq!(col, n);
    (q, lam)
}

/// Orthonormal DCT-II basis of length n (cell-centred, mirrored ends) and the eigenvalues
/// 2 - 2 cos(pi k / n) of -d_yy.
pub fn dct2_basis(n: usize) -> (Vec<f64>, Vec<f64>) {
    let nf = n as f64;
    let mut q = vec![0.0; n * n];
    let lam = (0..n)
        .map(|k| 2.0 - 2.0 * (PI * k as f64 / nf).cos())
        .collect();
    for r in 0..n {
        for k in 0..n {
            let a = if k == 0 {
                (1.0 / nf).sqrt()
            } else {
                (2.0 / nf).sqrt()
            };
            q[r * n + k] = a * (PI * k as f64 * (r as f64 + 0.5) / nf).cos();
        }
    }
    (q, lam)
}

fn transpose(q: &[f64], n: usize) -> Vec<f64> {
    let mut t = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            t[j * n + i] = q[i * n + j];
        }
    }
    t
}

impl Spectral {
    /// Tables for w x h boxes and the divisor 1 + dt M (S lam + kappa lam^2).
    pub fn new(w: usize, h: usize, dt: f64, m: f64, s: f64, kappa: f64) -> Self {
        let (qx, lx) = dft_basis(w);
        let (qy, ly) = dct2_basis(h);
        let mut inv = vec![0.0; w * h];
        for k in 0..h {
            for j in 0..w {
                let lam = lx[j] + ly[k];
                inv[k * w + j] = 1.0 / (1.0 + dt * m * (s * lam + kappa * lam * lam));
            }
        }
        // the mean mode exactly (lam may carry round-off from the cosines)
        inv[0] = 1.0;
        Spectral {
            w,
            h,
            qxt: transpose(&qx, w),
            qx,
            qyt: transpose(&qy, h),
            qy,
            inv,
            ez: Vec::new(),
            q1: Vec::new(),
            q2: Vec::new(),
        }
    }

    /// Tables for w x h boxes and the exponential integrators: per mode z = dt L,
    /// L = -M (kappa lam^2 + S lam), the factors e^z, dt phi1(z) and dt phi2(z)
    /// ([`phi1`], [`phi2`]). The (0, 0) mode has z = 0 exactly
    /// (1, dt, dt / 2), so the step conserves mass to round-off.
    pub fn etd(w: usize, h: usize, dt: f64, m: f64, s: f64, kappa: f64) -> Self {
        let (qx, lx) = dft_basis(w);
        let (qy, ly) = dct2_basis(h);
        let n = w * h;
        let (mut ez, mut q1, mut q2) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for k in 0..h {
            for j in 0..w {
                let lam = lx[j] + ly[k];
                let z = if k == 0 && j == 0 {
                    0.0
                } else {
                    -dt * m * (kappa * lam * lam + s * lam)
                };
                let i = k * w + j;
                ez[i] = z.exp();
                q1[i] = dt * phi1(z);
                q2[i] = dt * phi2(z);
            }
        }
        Spectral {
            w,
            h,
            qxt: transpose(&qx, w),
            qx,
            qyt: transpose(&qy, h),
            qy,
            inv: Vec::new(),
            ez,
            q1,
            q2,
        }
    }

    /// `a` (h x w, row-major, rows = y) -> its mode coefficients, in place (`b`: scratch).
    #[inline(always)]
    pub fn forward(&self, a: &mut [f64], b: &mut [f64]) {
        let (w, h) = (self.w, self.h);
        // b = a qx   (x transform of every row), a = qy^T b (y transform)
        matmul(&a[..h * w], &self.qx, &mut b[..h * w], h, w, w);
        matmul(&self.qyt, &b[..h * w], &mut a[..h * w], h, h, w);
    }

    /// Inverse of [`Spectral::forward`]: mode coefficients in `a` -> field, in place.
    #[inline(always)]
    pub fn backward(&self, a: &mut [f64], b: &mut [f64]) {
        let (w, h) = (self.w, self.h);
        // b = qy a   (back in y), a = b qx^T (back in x)
        matmul(&self.qy, &a[..h * w], &mut b[..h * w], h, h, w);
        matmul(&b[..h * w], &self.qxt, &mut a[..h * w], h, w, w);
    }

    /// Solve: on entry `a` (h x w, row-major, rows = y) holds R; on exit row r of phi^{n+1} is
    /// in `out[o0 + r * stride..][..w]`. `a` and `b` (same size) are overwritten.
    #[inline(always)]
    pub fn solve(&self, a: &mut [f64], b: &mut [f64], out: &mut [f64], o0: usize, stride: usize) {
        let (w, h) = (self.w, self.h);
        // to modes, scaled by the inverse divisor, back; then row by row into the caller's storage
        self.forward(a, b);
        for (x, &d) in a[..h * w].iter_mut().zip(&self.inv) {
            *x *= d;
        }
        self.backward(a, b);
        for r in 0..h {
            out[o0 + r * stride..][..w].copy_from_slice(&a[r * w..][..w]);
        }
    }
}

/// c (n x p) = a (n x q) b (q x p), all row-major; row-axpy order (inner loop contiguous).
#[inline(always)]
fn matmul(a: &[f64], b: &[f64], c: &mut [f64], n: usize, q: usize, p: usize) {
    if p == 32 {
        return matmul_p::<32>(a, b, c, n, q);
    }
    if p == 16 {
        return matmul_p::<16>(a, b, c, n, q);
    }
    for i in 0..n {
        let crow = &mut c[i * p..][..p];
        crow.fill(0.0);
        let arow = &a[i * q..][..q];
        for k in 0..q {
            let x = arow[k];
            let brow = &b[k * p..][..p];
            for j in 0..p {
                crow[j] += x * brow[j];
            }
        }
    }
}

/// `matmul` for a compile-time row length P: one row of c lives in registers (P / 4 vectors)
/// while the q rows of b stream past, instead of a load and a store of c per multiply-add.
#[inline(always)]
fn matmul_p<const P: usize>(a: &[f64], b: &[f64], c: &mut [f64], n: usize, q: usize) {
    for i in 0..n {
        let arow = &a[i * q..][..q];
        let mut acc = [0.0f64; P];
        for k in 0..q {
            let x = arow[k];
            let brow: &[f64; P] = b[k * P..][..P].try_into().unwrap();
            for j in 0..P {
                acc[j] += x * brow[j];
            }
        }
        c[i * P..][..P].copy_from_slice(&acc);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn orthonormal(q: &[f64], n: usize) {
        for i in 0..n {
            for j in 0..n {
                let d: f64 = (0..n).map(|r| q[r * n + i] * q[r * n + j]).sum();
                let e = if i == j { 1.0 } else { 0.0 };
                assert!((d - e).abs() < 1e-13, "{i} {j} {d}");
            }
        }
    }

    /// Each basis vector is an eigenvector of the 1-D stencil with the stated ghosts.
    #[test]
    fn bases_diagonalise_the_stencils() {
        for n in [5usize, 8, 32, 33] {
            let (q, lam) = dft_basis(n);
            orthonormal(&q, n);
            for m in 0..n {
                for c in 0..n {
                    let v = |c: usize| q[c * n + m];
                    let l = v((c + n - 1) % n) + v((c + 1) % n) - 2.0 * v(c);
                    assert!((l + lam[m] * v(c)).abs() < 1e-13);
                }
            }
            let (q, lam) = dct2_basis(n);
            orthonormal(&q, n);
            for k in 0..n {
                for r in 0..n {
                    let v = |r: usize| q[r * n + k];
                    let lo = if r == 0 { v(0) } else { v(r - 1) };
                    let hi = if r == n - 1 { v(n - 1) } else { v(r + 1) };
                    assert!((lo + hi - 2.0 * v(r) + lam[k] * v(r)).abs() < 1e-13);
                }
            }
        }
    }

    /// With dt = 0 the solve is the identity.
    #[test]
    fn solve_with_unit_divisor_is_identity() {
        let (w, h) = (12, 7);
        let sp = Spectral::new(w, h, 0.0, 0.1, 1.0, 1.0);
        let x: Vec<f64> = (0..w * h).map(|i| ((i * 37) % 11) as f64 - 3.0).collect();
        let mut a = x.clone();
        let mut b = vec![0.0; w * h];
        let mut out = vec![0.0; w * h];
        sp.solve(&mut a, &mut b, &mut out, 0, w);
        for (o, e) in out.iter().zip(&x) {
            assert!((o - e).abs() < 1e-12);
        }
    }

    /// Complex numbers, just enough for the contour integral below.
    #[derive(Clone, Copy)]
    struct C(f64, f64);
    impl C {
        fn sub(self, o: C) -> C {
            C(self.0 - o.0, self.1 - o.1)
        }
        fn mul(self, o: C) -> C {
            C(self.0 * o.0 - self.1 * o.1, self.0 * o.1 + self.1 * o.0)
        }
        fn div(self, o: C) -> C {
            let d = o.0 * o.0 + o.1 * o.1;
            C(
                (self.0 * o.0 + self.1 * o.1) / d,
                (self.1 * o.0 - self.0 * o.1) / d,
            )
        }
        fn exp(self) -> C {
            let e = self.0.exp();
            C(e * self.1.cos(), e * self.1.sin())
        }
    }

    /// phi1, phi2 by the Kassam–Trefethen contour mean over a circle of radius 1 around z (the
    /// closed forms evaluated only at |w| >= 1, so without cancellation): an independent
    /// reference, accurate to ~1e-15 for z in [-2000, 0].
    fn phi_contour(z: f64) -> (f64, f64) {
        let m = 128;
        let (mut s1, mut s2) = (0.0, 0.0);
        for j in 0..m {
            let th = std::f64::consts::PI * (j as f64 + 0.5) / m as f64 * 2.0;
            let wz = C(z + th.cos(), th.sin());
            let e = wz.exp();
            let one = C(1.0, 0.0);
            let p1 = e.sub(one).div(wz);
            let p2 = e.sub(one).sub(wz).div(wz.mul(wz));
            s1 += p1.0;
            s2 += p2.0;
        }
        (s1 / m as f64, s2 / m as f64)
    }

    /// Naive closed forms (what the series and exp_m1 guard against).
    fn naive(z: f64) -> (f64, f64) {
        ((z.exp() - 1.0) / z, (z.exp() - 1.0 - z) / (z * z))
    }

    #[test]
    fn phi_functions_are_accurate_for_small_and_large_z() {
        assert_eq!(phi1(0.0), 1.0);
        assert_eq!(phi2(0.0), 0.5);
        let mut zs: Vec<f64> = vec![-1e-300, -1e-12, -1e-8, -1e-5, -1e-3, -0.1, -0.5];
        zs.extend([
            -0.999, -1.0, -1.001, -1.5, -3.0, -10.0, -40.0, -300.0, -2000.0,
        ]);
        zs.extend([1e-10, 1e-4, 0.3, 0.999, 1.0, 2.0]); // not used by the step, still right
        for &z in &zs {
            let (c1, c2) = phi_contour(z);
            let (e1, e2) = ((phi1(z) - c1) / c1, (phi2(z) - c2) / c2);
            assert!(
                e1.abs() < 1e-14 && e2.abs() < 1e-14,
                "z = {z}: {e1:e} {e2:e}"
            );
            // the series against a 3-term Taylor expansion where that is exact to 1e-16
            if z.abs() < 1e-5 {
                assert!((phi1(z) - (1.0 + z / 2.0 + z * z / 6.0)).abs() < 1e-16);
                assert!((phi2(z) - (0.5 + z / 6.0 + z * z / 24.0)).abs() < 1e-16);
            }
            // the recurrence phi1 = 1 + z phi2
            assert!((phi1(z) - (1.0 + z * phi2(z))).abs() < 4e-16 * (1.0 + z.abs() * phi2(z)));
        }
        // the test would catch the naive formulas: they are off by far more near 0
        let z = -1e-7;
        let (c1, c2) = phi_contour(z);
        let (n1, n2) = naive(z);
        assert!(((n2 - c2) / c2).abs() > 1e-4 && ((n1 - c1) / c1).abs() > 1e-10);
    }
}
