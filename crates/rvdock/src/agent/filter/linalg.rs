//! The small dense algebra the filters share: the matrix exponential of an error-state
//! Jacobian, the Joseph-form Kalman update, and the 1-σ of a 3×3 covariance block.

use nalgebra::{Matrix3, Matrix6, Rotation3, SMatrix, SVector};

/// `exp(A)` by an 8th-order Taylor series with scaling and squaring: `A` is scaled by `2^{-s}`
/// until its ∞-norm is at most 1/8, the series is summed, and the result squared `s` times.
/// The truncation error of the scaled series is below `(1/8)⁹/9! ≈ 2e-14`; one control step
/// (`‖A dt‖ ≲ 0.05`) needs no squaring. Each term is `T X · (1/k)`, as in [`exp_phi1`].
pub(crate) fn expm<const N: usize>(a: &SMatrix<f64, N, N>) -> SMatrix<f64, N, N> {
    let norm = inf_norm(a);
    let mut s = 0;
    let mut scale = 1.0;
    while norm * scale > 0.125 && s < 60 {
        scale *= 0.5;
        s += 1;
    }
    let x = a * scale;
    let mut term = SMatrix::<f64, N, N>::identity();
    let mut sum = term;
    for k in 1..=8 {
        term = term * x * (1.0 / k as f64);
        sum += term;
    }
    for _ in 0..s {
        sum = sum * sum;
    }
    sum
}

/// `‖A‖∞`, the largest absolute row sum: [`expm`] needs no squaring when it is at most 1/8.
pub(crate) fn inf_norm<const N: usize>(a: &SMatrix<f64, N, N>) -> f64 {
    (0..N)
        .map(|i| (0..N).map(|j| a[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// `r` made orthonormal to rounding again by one Newton step of its polar decomposition,
/// `R ← R (3I − RᵀR)/2` (a rotation composed step after step would otherwise drift off SO(3)
/// by its rounding errors; the step removes a departure `ε` down to `O(ε²)`).
pub(crate) fn renormalized(r: &Rotation3<f64>) -> Rotation3<f64> {
    let m = r.matrix();
    let fix = (Matrix3::identity() * 3.0 - m.transpose() * m) * 0.5;
    Rotation3::from_matrix_unchecked(m * fix)
}

/// `E = exp(A h)` and `Φ₁ = ∫₀ʰ exp(A σ) dσ` of a 6×6 `A`: the series
/// `E = Σ (Ah)^k/k!`, `Φ₁ = h Σ (Ah)^k/(k+1)!` on `h/2^s` with `‖A h/2^s‖∞ ≤ 1/8`, summed until
/// a term is below 1e-18 of the sum, then doubled `s` times by `Φ₁(2h) = (I + E(h)) Φ₁(h)`,
/// `E(2h) = E(h)²`.
///
/// When `A = [[A₀₀, I], [0, A₁₁]]` (the attitude filter's core: `δθ̇ = −ω̂^× δθ + δω`) and
/// no scaling is needed, the terms are summed by their three non-zero 3×3 blocks,
///
/// ```text
///   T₀₀ ← T₀₀ X₀₀/k,   T₀₁ ← (T₀₀ h + T₀₁ X₁₁)/k,   T₁₁ ← T₁₁ X₁₁/k     (X = A h),
/// ```
///
/// each entry the dense product's sum in its order without its zero terms: the same values
/// at a quarter of the work. In both, `/k` is a product with the reciprocal `1/k` (one
/// division per term instead of one per entry; a division costs several products).
pub(crate) fn exp_phi1(a: &Matrix6<f64>, h: f64) -> (Matrix6<f64>, Matrix6<f64>) {
    let triangular = (0..3).all(|i| (0..3).all(|j| a[(3 + i, j)] == 0.0))
        && (0..3).all(|i| (0..3).all(|j| a[(i, 3 + j)] == if i == j { 1.0 } else { 0.0 }));
    if triangular && inf_norm(a) * h.abs() <= 0.125 {
        exp_phi1_blocks(a, h)
    } else {
        exp_phi1_dense(a, h)
    }
}

/// [`exp_phi1`] of a block upper-triangular `A` with `A₀₁ = I`, `‖A h‖∞ ≤ 1/8`.
fn exp_phi1_blocks(a: &Matrix6<f64>, h: f64) -> (Matrix6<f64>, Matrix6<f64>) {
    let x = a * h;
    let x00: Matrix3<f64> = x.fixed_view::<3, 3>(0, 0).into_owned();
    let x11: Matrix3<f64> = x.fixed_view::<3, 3>(3, 3).into_owned();
    let prod = |t: &Matrix3<f64>, m: &Matrix3<f64>, i: usize, j: usize| {
        t[(i, 0)] * m[(0, j)] + t[(i, 1)] * m[(1, j)] + t[(i, 2)] * m[(2, j)]
    };
    let i3 = Matrix3::<f64>::identity();
    let (mut t00, mut t01, mut t11) = (i3, Matrix3::zeros(), i3);
    let (mut e00, mut e01, mut e11) = (i3, Matrix3::zeros(), i3);
    let (mut p00, mut p01, mut p11) = (i3 * h, Matrix3::zeros(), i3 * h);
    for k in 1..30 {
        let inv = 1.0 / k as f64;
        let n00 = Matrix3::from_fn(|i, j| prod(&t00, &x00, i, j) * inv);
        let n01 = Matrix3::from_fn(|i, j| {
            (t00[(i, j)] * h
                + t01[(i, 0)] * x11[(0, j)]
                + t01[(i, 1)] * x11[(1, j)]
                + t01[(i, 2)] * x11[(2, j)])
                * inv
        });
        let n11 = Matrix3::from_fn(|i, j| prod(&t11, &x11, i, j) * inv);
        (t00, t01, t11) = (n00, n01, n11);
        e00 += t00;
        e01 += t01;
        e11 += t11;
        let c = h / (k + 1) as f64;
        p00 += t00 * c;
        p01 += t01 * c;
        p11 += t11 * c;
        // Every entry below 1e-18 (the largest, as the dense path asks, but stopping at the
        // first that is not).
        let small = |m: &Matrix3<f64>| m.iter().all(|v| v.abs() < 1e-18);
        if small(&t00) && small(&t01) && small(&t11) {
            break;
        }
    }
    let join = |b00: &Matrix3<f64>, b01: &Matrix3<f64>, b11: &Matrix3<f64>| {
        let mut m = Matrix6::zeros();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(b00);
        m.fixed_view_mut::<3, 3>(0, 3).copy_from(b01);
        m.fixed_view_mut::<3, 3>(3, 3).copy_from(b11);
        m
    };
    (join(&e00, &e01, &e11), join(&p00, &p01, &p11))
}

/// [`exp_phi1`] by dense 6×6 products, with scaling and squaring.
fn exp_phi1_dense(a: &Matrix6<f64>, h: f64) -> (Matrix6<f64>, Matrix6<f64>) {
    let norm = inf_norm(a);
    let mut s = 0;
    let mut hs = h;
    while norm * hs.abs() > 0.125 && s < 60 {
        hs *= 0.5;
        s += 1;
    }
    let x = a * hs;
    let i6 = Matrix6::<f64>::identity();
    let mut e = i6;
    let mut phi = i6 * hs;
    let mut term = i6;
    for k in 1..30 {
        term = term * x * (1.0 / k as f64);
        e += term;
        let t1 = term * (hs / (k + 1) as f64);
        phi += t1;
        if term.amax() < 1e-18 {
            break;
        }
    }
    for _ in 0..s {
        phi = (i6 + e) * phi;
        e = e * e;
    }
    (e, phi)
}

/// The process noise of a step of [`propagate_factored`]: per axis the kinematic form
/// `[[q_rr, q_rv], [q_rv, q_vv]]` ([`kinematic_q`]) on the core's two triads (states `k` and
/// `3 + k`), and an independent walk on each parameter, the diagonal `walks`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct BlockNoise<const M: usize> {
    /// `(q_rr, q_rv, q_vv)`.
    pub(crate) kinematic: (f64, f64, f64),
    /// The variance each parameter's walk adds.
    pub(crate) walks: SVector<f64, M>,
}

impl<const M: usize> BlockNoise<M> {
    /// The `N × N` matrix (`N = 6 + M`).
    pub(crate) fn dense<const N: usize>(&self) -> SMatrix<f64, N, N> {
        debug_assert_eq!(N, 6 + M);
        let (qrr, qrv, qvv) = self.kinematic;
        let mut q = SMatrix::<f64, N, N>::zeros();
        for k in 0..3 {
            q[(k, k)] = qrr;
            q[(k, 3 + k)] = qrv;
            q[(3 + k, k)] = qrv;
            q[(3 + k, 3 + k)] = qvv;
        }
        for m in 0..M {
            q[(6 + m, 6 + m)] = self.walks[m];
        }
        q
    }

    /// `Q[(i, j)]` of the core block, `i, j < 6`.
    fn core(&self, i: usize, j: usize) -> f64 {
        let (qrr, qrv, qvv) = self.kinematic;
        match (i % 3 == j % 3, i < 3, j < 3) {
            (false, _, _) => 0.0,
            (true, true, true) => qrr,
            (true, false, false) => qvv,
            _ => qrv,
        }
    }
}

/// `P ← F P Fᵀ + Q` for `F = [[E, C D], [0, I]]`: six core states driven through a rank-3
/// channel (`C`, 6×3: the three axes of an acceleration into the core; `D`, 3×`M`: each
/// parameter's effect on that acceleration) by `M = N − 6` parameters that the step leaves
/// unchanged. With `B = C D` the blocks are
///
/// ```text
///   P_cc ← E P_cc Eᵀ + E P_cp Bᵀ + B P_pc Eᵀ + B P_pp Bᵀ,    P_cp ← E P_cp + B P_pp,    P_pp ← P_pp
/// ```
///
/// evaluated through the channel: `X = E P_cp`, `Y = D P_pp`, `Z = X Dᵀ`, `W = Y Dᵀ`
/// (3×3), `V = Z + ½ C W`, and
///
/// ```text
///   P_cc ← (E P_cc) Eᵀ + V Cᵀ + C Vᵀ,    P_cp ← X + C Y
/// ```
///
/// (the attitude filter's 18 states: about 2000 products against the 2600 of `B` formed
/// and the 4300 of forming it as `Φ₁ A_p`; `2N³` for the dense product). `P_cc` is formed on
/// its lower triangle and mirrored, and `P_cp`, `P_pc` from the same sums, so `P` stays
/// exactly symmetric. `Q` adds on its non-zero entries only.
pub(crate) fn propagate_factored<const N: usize, const M: usize>(
    p: &mut SMatrix<f64, N, N>,
    e: &Matrix6<f64>,
    c: &SMatrix<f64, 6, 3>,
    d: &SMatrix<f64, 3, M>,
    q: &BlockNoise<M>,
) {
    debug_assert_eq!(N, 6 + M);
    let x: SMatrix<f64, 6, M> = e * p.fixed_view::<6, M>(0, 6);
    let y: SMatrix<f64, 3, M> = d * p.fixed_view::<M, M>(6, 6);
    let w: Matrix3<f64> = y * d.transpose();
    let v: SMatrix<f64, 6, 3> = x * d.transpose() + c * (0.5 * w);
    let t: Matrix6<f64> = e * p.fixed_view::<6, 6>(0, 0);
    let cy: SMatrix<f64, 6, M> = c * y;
    // Each core entry is `Q_ij + Σ_k T_ik E_jk + Σ_a (V_ia C_ja + C_ia V_ja)`, summed in that
    // order, with row `j` of `E`, `C` and `V` read once per column.
    let (ts, vs, cs) = (t.as_slice(), v.as_slice(), c.as_slice());
    for j in 0..6 {
        let ej: [f64; 6] = std::array::from_fn(|k| e[(j, k)]);
        let cj: [f64; 3] = std::array::from_fn(|a| c[(j, a)]);
        let vj: [f64; 3] = std::array::from_fn(|a| v[(j, a)]);
        for i in j..6 {
            let mut s = q.core(i, j);
            for k in 0..6 {
                s += ts[6 * k + i] * ej[k];
            }
            for a in 0..3 {
                s += vs[6 * a + i] * cj[a] + cs[6 * a + i] * vj[a];
            }
            p[(i, j)] = s;
            p[(j, i)] = s;
        }
    }
    for m in 0..M {
        for i in 0..6 {
            let s = x[(i, m)] + cy[(i, m)];
            p[(i, 6 + m)] = s;
            p[(6 + m, i)] = s;
        }
        p[(6 + m, 6 + m)] += q.walks[m];
    }
}

/// `P ← F P Fᵀ + Q` for `F = [[E, G], [0, I]]` with a general `G` (6×`M`): the transition of
/// several steps of [`propagate_factored`]'s model taken at once, whose parameter block is no
/// longer a rank-3 channel. With `T = E P_cc + G P_pc` and `X = E P_cp + G P_pp`,
///
/// ```text
///   P_cc ← T Eᵀ + X Gᵀ + Q_cc,    P_cp ← X,    P_pp ← P_pp + Q_pp
/// ```
///
/// (`36 (6 + M) + 6 M (6 + M) + 21 (6 + M)` products, against `2 N³` for the dense product).
/// `P_cc` is formed on its lower triangle and mirrored, so `P` stays exactly symmetric.
pub(crate) fn propagate_transition<const N: usize, const M: usize>(
    p: &mut SMatrix<f64, N, N>,
    e: &Matrix6<f64>,
    g: &SMatrix<f64, 6, M>,
    q: &BlockNoise<M>,
) {
    debug_assert_eq!(N, 6 + M);
    let pcc = p.fixed_view::<6, 6>(0, 0);
    let pcp = p.fixed_view::<6, M>(0, 6);
    let t: Matrix6<f64> = e * pcc + g * pcp.transpose();
    let x: SMatrix<f64, 6, M> = e * pcp + g * p.fixed_view::<M, M>(6, 6);
    for j in 0..6 {
        for i in j..6 {
            let mut s = q.core(i, j);
            for k in 0..6 {
                s += t[(i, k)] * e[(j, k)];
            }
            for m in 0..M {
                s += x[(i, m)] * g[(j, m)];
            }
            p[(i, j)] = s;
            p[(j, i)] = s;
        }
    }
    for m in 0..M {
        for i in 0..6 {
            p[(i, 6 + m)] = x[(i, m)];
            p[(6 + m, i)] = x[(i, m)];
        }
        p[(6 + m, 6 + m)] += q.walks[m];
    }
}

/// `P ← G P Gᵀ` for `G = [[G₃, 0], [0, I]]` (the reset Jacobian of a multiplicative attitude
/// error, `G₃ = I − ½ δθ^×`): only the first three rows and columns change, at `6 N · 3`
/// operations instead of the `2 N³` of the dense product, each entry the dense product's sum
/// in the same order without its zero terms (bit for bit the same).
pub(crate) fn reset_leading_block<const N: usize>(p: &mut SMatrix<f64, N, N>, g3: &Matrix3<f64>) {
    // `A = G P` changes rows 0..3 only: in place, one column at a time.
    for j in 0..N {
        let c = [p[(0, j)], p[(1, j)], p[(2, j)]];
        for i in 0..3 {
            p[(i, j)] = g3[(i, 0)] * c[0] + g3[(i, 1)] * c[1] + g3[(i, 2)] * c[2];
        }
    }
    // `A Gᵀ` changes columns 0..3 only: in place, one row at a time.
    for i in 0..N {
        let r = [p[(i, 0)], p[(i, 1)], p[(i, 2)]];
        for j in 0..3 {
            p[(i, j)] = r[0] * g3[(j, 0)] + r[1] * g3[(j, 1)] + r[2] * g3[(j, 2)];
        }
    }
}

/// [`reset_leading_block`] of an exactly symmetric `P`, and the symmetrization it needs: only
/// the leading 3×3 block can come out unsymmetric. An entry `(i, j)` with `i < 3 ≤ j` is
/// `Σₐ G₃,ᵢₐ P_aj` from the row pass and its mirror `Σₐ P_ja G₃,ᵢₐ` from the column pass, the
/// same products summed in the same order; the block `P_pp` is untouched. So averaging the
/// leading block with its transpose gives the bits of symmetrizing the whole.
pub(crate) fn reset_symmetric<const N: usize>(p: &mut SMatrix<f64, N, N>, g3: &Matrix3<f64>) {
    reset_leading_block(p, g3);
    debug_assert!(
        (0..N).all(|i| (3.max(i + 1)..N).all(|j| p[(i, j)].to_bits() == p[(j, i)].to_bits())),
        "the reset covariance is not symmetric outside its leading block"
    );
    for i in 0..3 {
        for j in i + 1..3 {
            let m = 0.5 * (p[(i, j)] + p[(j, i)]);
            p[(i, j)] = m;
            p[(j, i)] = m;
        }
    }
}

/// Make `p` exactly symmetric.
pub(crate) fn symmetrize<const N: usize>(p: &mut SMatrix<f64, N, N>) {
    for i in 0..N {
        for j in i + 1..N {
            let m = 0.5 * (p[(i, j)] + p[(j, i)]);
            p[(i, j)] = m;
            p[(j, i)] = m;
        }
    }
}

/// `χ²_{1−10⁻⁹}(m)` for `m = 1 … 6`: the innovation gate of [`joseph_update`]. A
/// consistent filter exceeds it at one update in a billion (a campaign of a thousand paper
/// runs makes about 10⁷ updates), a model that has lost the truth at once.
pub(crate) const GATE: [f64; 6] = [
    37.324893, 41.446532, 44.841275, 47.879456, 50.692194, 53.344573,
];

/// The Kalman update of the error `δx` (zero before the update) and covariance `P` with the
/// innovation `y = z − h(x̂)` of a measurement of the `M` states `off .. off + M` (the
/// Jacobian `H = [0 I 0]` selects them) and measurement covariance `R`, in Joseph form:
///
/// ```text
///   S = H P Hᵀ + R,   K = P Hᵀ S⁻¹,   δx ← δx + K y,   P ← (I − K H) P (I − K H)ᵀ + K R Kᵀ
/// ```
///
/// Returns the normalized innovation squared `NIS = yᵀ S⁻¹ y`, or `None` (nothing changed)
/// when `S` is not positive definite.
///
/// **Gate.** An innovation beyond [`GATE`] says that the model has lost the truth (an
/// actuator that does not deliver what it reports, a long dropout): `P` is first inflated by
/// `NIS/m`, so that the estimate follows the measurement instead of a prediction it can no
/// longer trust, and so that the parameters (biases, scale factors) can move again. The NIS
/// returned is the one before the inflation.
///
/// **Form.** `H` is a selection, so `P Hᵀ` is `M` columns of `P` and `H P` their
/// transpose. The Joseph form is evaluated expanded, for any gain `K`:
///
/// ```text
///   (I − K H) P (I − K H)ᵀ + K R Kᵀ = P − K (H P) − W Kᵀ,    W = P Hᵀ − K S
/// ```
///
/// on the lower triangle, mirrored (so `P` stays exactly symmetric): `N (N + 1) M` products
/// instead of the `N² (3M + 2)` of the two products of the factored form. It is the same
/// function of `K`, so it keeps the Joseph form's insensitivity to an error `δK` of the
/// gain (the result moves by `δK S δKᵀ`, second order); `W`, zero for the exact gain, holds
/// the gain's rounding. The dense factored form is the test's reference
/// (`joseph_update_dense`).
pub(crate) fn joseph_update<const N: usize, const M: usize>(
    dx: &mut SVector<f64, N>,
    p: &mut SMatrix<f64, N, N>,
    off: usize,
    y: &SVector<f64, M>,
    r: &SMatrix<f64, M, M>,
) -> Option<f64> {
    debug_assert!(off + M <= N);
    let mut pht = columns::<N, N, M>(p, off);
    let mut chol = (pht.fixed_rows::<M>(off) + r).cholesky()?;
    let nis = y.dot(&chol.solve(y));
    if M <= GATE.len() && nis > GATE[M - 1] {
        *p *= nis / M as f64;
        pht = columns::<N, N, M>(p, off);
        chol = (pht.fixed_rows::<M>(off) + r).cholesky()?;
    }
    // K = P Hᵀ S⁻¹, i.e. Kᵀ = S⁻¹ H P (S and P symmetric).
    let k = gain(chol.l_dirty(), &pht);
    *dx += k * y;
    let s = pht.fixed_rows::<M>(off) + r;
    joseph_covariance(p, &pht, &k, &s);
    Some(nis)
}

/// `K = P Hᵀ S⁻¹` from the Cholesky factor `S = L Lᵀ` (its lower triangle; the entries above
/// the diagonal are not read): each row `k` of `K` solves `L z = (P Hᵀ)ₖᵀ`, then `Lᵀ kᵀ = z`.
/// The operations are those of `Cholesky::solve` on `(P Hᵀ)ᵀ` in their order (a division by
/// each pivot, the forward eliminations `zⱼ − zᵢ Lⱼᵢ`, the back substitution's sums from zero),
/// on arrays instead of the views and strided iterators that it steps through for each of the
/// `N` right-hand sides: the same bits at a fraction of the instructions.
fn gain<const N: usize, const M: usize>(
    l: &SMatrix<f64, M, M>,
    pht: &SMatrix<f64, N, M>,
) -> SMatrix<f64, N, M> {
    let mut k = SMatrix::<f64, N, M>::zeros();
    for row in 0..N {
        let mut b: [f64; M] = std::array::from_fn(|c| pht[(row, c)]);
        for i in 0..M {
            let coeff = b[i] / l[(i, i)];
            b[i] = coeff;
            for j in i + 1..M {
                b[j] += -coeff * l[(j, i)];
            }
        }
        for i in (0..M).rev() {
            let mut dot = 0.0;
            for j in i + 1..M {
                dot += l[(j, i)] * b[j];
            }
            b[i] = (b[i] - dot) / l[(i, i)];
        }
        for c in 0..M {
            k[(row, c)] = b[c];
        }
    }
    k
}

/// Columns `off .. off + M` of `a`, copied as the contiguous run of entries they are
/// (`into_owned` of the view steps an iterator through them one entry at a time).
pub(crate) fn columns<const R: usize, const C: usize, const M: usize>(
    a: &SMatrix<f64, R, C>,
    off: usize,
) -> SMatrix<f64, R, M> {
    SMatrix::from_column_slice(&a.as_slice()[off * R..(off + M) * R])
}

/// `P ← (I − K H) P (I − K H)ᵀ + K R Kᵀ` for any gain `K`, given `P Hᵀ` and `S = H P Hᵀ + R`
/// of a selection `H` ([`joseph_update`], § Form): `P − K (P Hᵀ)ᵀ − W Kᵀ` with
/// `W = P Hᵀ − K S`, on the lower triangle, mirrored.
///
/// Each entry is `((P_ij − t₀) − t₁) − …` with `t_c = K_ic (P Hᵀ)_jc + W_ic K_jc`, in that
/// order, with row `j` of `P Hᵀ` and `K` read once per column of `P`. The rows of a column
/// are taken in pairs from an even one (a pair's two sums share their operands `a_c`, `b_c`
/// and become vector instructions: 11 % fewer instructions for the attitude filter's gyro
/// update than row by row); each entry is the same sum either way.
fn joseph_covariance<const N: usize, const M: usize>(
    p: &mut SMatrix<f64, N, N>,
    pht: &SMatrix<f64, N, M>,
    k: &SMatrix<f64, N, M>,
    s: &SMatrix<f64, M, M>,
) {
    let w = pht - k * s;
    let (ks, ws) = (k.as_slice(), w.as_slice());
    let ps = p.as_mut_slice();
    for j in 0..N {
        let a: [f64; M] = std::array::from_fn(|c| pht[(j, c)]);
        let b: [f64; M] = std::array::from_fn(|c| k[(j, c)]);
        // Rows from an even one, two at a time (the same operations on both, which the
        // compiler pairs into vector instructions); the row above the diagonal that this
        // may add is overwritten by the mirroring below.
        let mut i = j & !1;
        while i + 2 <= N {
            let mut acc = [ps[j * N + i], ps[j * N + i + 1]];
            for c in 0..M {
                for (d, e) in acc.iter_mut().enumerate() {
                    *e -= ks[c * N + i + d] * a[c] + ws[c * N + i + d] * b[c];
                }
            }
            ps[j * N + i] = acc[0];
            ps[j * N + i + 1] = acc[1];
            i += 2;
        }
        if i < N {
            let mut acc = ps[j * N + i];
            for c in 0..M {
                acc -= ks[c * N + i] * a[c] + ws[c * N + i] * b[c];
            }
            ps[j * N + i] = acc;
        }
    }
    for j in 0..N {
        for i in j + 1..N {
            ps[i * N + j] = ps[j * N + i];
        }
    }
}

/// The 1-σ of a 3×3 covariance block along its worst direction: `sqrt(λ_max)`. A sphere of
/// radius `k σ` then contains the `k`-σ ellipsoid.
///
/// `λ_max` in closed form (the trigonometric solution of the characteristic cubic): with
/// `q = tr A/3`, `p² = ‖A − qI‖²_F/6` and `r = det((A − qI)/p)/2 ∈ [−1, 1]`,
///
/// ```text
///   λ_max = q + 2p cos(acos(r)/3)
/// ```
///
/// (`A` diagonal: its largest entry). For a positive semi-definite `A`, `λ_max ≥ tr A/3`, so
/// the rounding of `A − qI`, about `ε q`, is a relative error of `λ_max` of a few `ε`.
/// `acos` has a branch point at `r = −1` (the two largest eigenvalues equal), where an error
/// `δr` of `r` moves `λ_max` by `p √δr`: at most about `10⁻⁸ λ_max` there, a ten-billionth of
/// a metre on a 1-cm σ.
pub(crate) fn sigma_max(p: &Matrix3<f64>) -> f64 {
    let a = 0.5 * (p + p.transpose());
    let off = a[(0, 1)] * a[(0, 1)] + a[(0, 2)] * a[(0, 2)] + a[(1, 2)] * a[(1, 2)];
    let lambda = if off == 0.0 {
        a[(0, 0)].max(a[(1, 1)]).max(a[(2, 2)])
    } else {
        let q = a.trace() / 3.0;
        let d = a - Matrix3::identity() * q;
        let pp =
            ((d[(0, 0)] * d[(0, 0)] + d[(1, 1)] * d[(1, 1)] + d[(2, 2)] * d[(2, 2)] + 2.0 * off)
                / 6.0)
                .sqrt();
        let r = ((d / pp).determinant() / 2.0).clamp(-1.0, 1.0);
        q + 2.0 * pp * (r.acos() / 3.0).cos()
    };
    if lambda.is_finite() {
        lambda.max(0.0).sqrt()
    } else {
        // A bounded fallback: the trace bounds the largest eigenvalue of a PSD matrix.
        a.trace().max(0.0).sqrt()
    }
}

/// `q² · [[dt³/3, dt²/2], [dt²/2, dt]]` per axis: the covariance that a white acceleration of
/// density `q` (per axis) adds to a position and velocity over `dt`.
pub(crate) fn kinematic_q(q: f64, dt: f64) -> (f64, f64, f64) {
    let q2 = q * q;
    (q2 * dt * dt * dt / 3.0, q2 * dt * dt / 2.0, q2 * dt)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::xorshift;
    use nalgebra::{Matrix4, Vector2, Vector3};

    /// The series agrees with nalgebra's Padé exponential, for small and for large arguments.
    #[test]
    fn expm_matches_pade() {
        for scale in [1e-3, 0.05, 1.0, 7.0] {
            let a = Matrix4::new(
                0.1, -0.7, 0.3, 0.0, 0.7, 0.2, -0.4, 0.5, -0.3, 0.4, -0.1, 0.9, 0.0, -0.5, -0.9,
                0.3,
            ) * scale;
            let want = a.exp();
            let got = expm(&a);
            assert!(
                (got - want).norm() <= 1e-12 * want.norm(),
                "scale {scale}: {:e}",
                (got - want).norm() / want.norm()
            );
        }
    }

    /// `E` and `Φ₁` against the exponential of the augmented matrix `[[A h, I h], [0, 0]]`,
    /// whose top blocks they are.
    #[test]
    fn exp_phi1_matches_the_augmented_exponential() {
        let a = Matrix6::from_fn(|i, j| ((i * 7 + j * 3) % 5) as f64 * 0.1 - 0.2);
        for h in [0.01, 0.5, 4.0] {
            let mut m = SMatrix::<f64, 12, 12>::zeros();
            m.fixed_view_mut::<6, 6>(0, 0).copy_from(&(a * h));
            m.fixed_view_mut::<6, 6>(0, 6)
                .copy_from(&(Matrix6::identity() * h));
            let x = m.exp();
            let (e, phi) = exp_phi1(&a, h);
            let e_want = x.fixed_view::<6, 6>(0, 0).into_owned();
            let p_want = x.fixed_view::<6, 6>(0, 6).into_owned();
            assert!((e - e_want).norm() < 1e-12 * e_want.norm(), "h {h}");
            assert!((phi - p_want).norm() < 1e-12 * p_want.norm(), "h {h}");
        }
    }

    /// The block-triangular series is the dense one: the same values, on random cores of
    /// the attitude filter's shape; a general `A` and a long step take the dense path.
    #[test]
    fn block_exp_phi1_is_the_dense_one() {
        let mut rnd = xorshift(0x853c_49e6_748f_ea9b_u64);
        for trial in 0..200 {
            let mut a = Matrix6::zeros();
            a.fixed_view_mut::<3, 3>(0, 0)
                .copy_from(&(-crate::math::so3::hat(&Vector3::new(rnd(), rnd(), rnd()))));
            a.fixed_view_mut::<3, 3>(0, 3)
                .copy_from(&Matrix3::identity());
            a.fixed_view_mut::<3, 3>(3, 3)
                .copy_from(&Matrix3::from_fn(|_, _| rnd() * 0.8));
            let h = [0.01, 0.05, 0.001][trial % 3];
            assert!(inf_norm(&a) * h <= 0.125);
            let (e1, p1) = exp_phi1(&a, h);
            let (e2, p2) = exp_phi1_dense(&a, h);
            assert!(
                e1.iter().zip(e2.iter()).all(|(x, y)| x == y),
                "trial {trial} E"
            );
            assert!(
                p1.iter().zip(p2.iter()).all(|(x, y)| x == y),
                "trial {trial} Φ₁"
            );
        }
    }

    /// A random covariance, core transition `E` and noise for a propagation test, over six
    /// decades of scale (`scale`, for the parameter block).
    fn random_case<const N: usize, const M: usize>(
        rnd: &mut impl FnMut() -> f64,
        trial: usize,
    ) -> (SMatrix<f64, N, N>, Matrix6<f64>, BlockNoise<M>, f64) {
        let l = SMatrix::<f64, N, N>::from_fn(|i, j| if j <= i { rnd() } else { 0.0 });
        let e = Matrix6::identity() + Matrix6::from_fn(|_, _| 0.1 * rnd());
        let q = BlockNoise::<M> {
            kinematic: (1e-4 * rnd().abs(), 1e-3 * rnd(), 1e-2 * rnd().abs()),
            walks: SVector::<f64, M>::from_fn(|_, _| 1e-3 * rnd().abs()),
        };
        (l * l.transpose(), e, q, [1e-3, 1.0, 1e3][trial % 3])
    }

    /// `got` within `10⁻¹³ bound` of `want`, entry by entry, and exactly symmetric.
    fn assert_within_rounding<const N: usize>(
        got: &SMatrix<f64, N, N>,
        want: &SMatrix<f64, N, N>,
        bound: &SMatrix<f64, N, N>,
        trial: usize,
    ) {
        for i in 0..N {
            for j in 0..N {
                assert!(
                    (got[(i, j)] - want[(i, j)]).abs() <= 1e-13 * bound[(i, j)],
                    "N {N} trial {trial} ({i}, {j}): {:e} against {:e}",
                    got[(i, j)] - want[(i, j)],
                    bound[(i, j)]
                );
                assert_eq!(got[(i, j)].to_bits(), got[(j, i)].to_bits());
            }
        }
    }

    /// `F = [[E, B], [0, I]]`.
    fn block_transition<const N: usize, const M: usize>(
        e: &Matrix6<f64>,
        b: &SMatrix<f64, 6, M>,
    ) -> SMatrix<f64, N, N> {
        let mut f = SMatrix::<f64, N, N>::identity();
        f.fixed_view_mut::<6, 6>(0, 0).copy_from(e);
        f.fixed_view_mut::<6, M>(0, 6).copy_from(b);
        f
    }

    /// `propagate_factored::<N, M>` against the dense `F P Fᵀ + Q` (`F` with `B = C D`
    /// formed) on random covariances, transitions, channels and noises over six decades of
    /// scale: entrywise within `10⁻¹³ |F| |P| |F|ᵀ`, the rounding bound of either evaluation
    /// (`|F|` with `|C| |D|` in place of `|B|`), and exactly symmetric.
    fn check_factored_against_dense<const N: usize, const M: usize>(rnd: &mut impl FnMut() -> f64) {
        for trial in 0..100 {
            let (p0, e, q, scale) = random_case::<N, M>(rnd, trial);
            let c = SMatrix::<f64, 6, 3>::from_fn(|_, _| scale * rnd());
            let d = SMatrix::<f64, 3, M>::from_fn(|_, _| rnd());
            let f = block_transition::<N, M>(&e, &(c * d));
            let want = f * p0 * f.transpose() + q.dense::<N>();
            let fa = block_transition::<N, M>(&e.abs(), &(c.abs() * d.abs()));
            let bound = fa * p0.abs() * fa.transpose() + q.dense::<N>().abs();
            let mut got = p0;
            propagate_factored::<N, M>(&mut got, &e, &c, &d, &q);
            assert_within_rounding(&got, &want, &bound, trial);
        }
    }

    /// [`propagate_transition`] against the dense product, as
    /// [`check_factored_against_dense`], with a general parameter block.
    fn check_transition_against_dense<const N: usize, const M: usize>(
        rnd: &mut impl FnMut() -> f64,
    ) {
        for trial in 0..100 {
            let (p0, e, q, scale) = random_case::<N, M>(rnd, trial);
            let g = SMatrix::<f64, 6, M>::from_fn(|_, _| scale * rnd());
            let f = block_transition::<N, M>(&e, &g);
            let want = f * p0 * f.transpose() + q.dense::<N>();
            let bound = f.abs() * p0.abs() * f.abs().transpose() + q.dense::<N>().abs();
            let mut got = p0;
            propagate_transition::<N, M>(&mut got, &e, &g, &q);
            assert_within_rounding(&got, &want, &bound, trial);
        }
    }

    /// The transition of several steps, with a general parameter block, at the translation
    /// filter's size and two more.
    #[test]
    fn transition_propagation_is_the_dense_product() {
        let mut rnd = xorshift(0x9e37_79b9_7f4a_7c15_u64);
        check_transition_against_dense::<15, 9>(&mut rnd);
        check_transition_against_dense::<9, 3>(&mut rnd);
        check_transition_against_dense::<7, 1>(&mut rnd);
    }

    /// At the sizes of the filters that propagate through a channel (the translation's 15
    /// states, the attitude's 18) and two more.
    #[test]
    fn factored_propagation_is_the_dense_product() {
        let mut rnd = xorshift(0x2545_f491_4f6c_dd1d_u64);
        check_factored_against_dense::<15, 9>(&mut rnd);
        check_factored_against_dense::<18, 12>(&mut rnd);
        check_factored_against_dense::<9, 3>(&mut rnd);
        check_factored_against_dense::<7, 1>(&mut rnd);
    }

    /// The Joseph update as written, with dense products and a general `H`: the reference
    /// of the structured one.
    fn joseph_update_dense<const N: usize, const M: usize>(
        dx: &mut SVector<f64, N>,
        p: &mut SMatrix<f64, N, N>,
        h: &SMatrix<f64, M, N>,
        y: &SVector<f64, M>,
        r: &SMatrix<f64, M, M>,
    ) -> Option<f64> {
        let mut pht = *p * h.transpose();
        let mut chol = (h * pht + r).cholesky()?;
        let nis = y.dot(&chol.solve(y));
        if M <= GATE.len() && nis > GATE[M - 1] {
            *p *= nis / M as f64;
            pht = *p * h.transpose();
            chol = (h * pht + r).cholesky()?;
        }
        let k: SMatrix<f64, N, M> = chol.solve(&pht.transpose()).transpose();
        *dx += k * y;
        let ikh = SMatrix::<f64, N, N>::identity() - k * h;
        *p = ikh * *p * ikh.transpose() + k * r * k.transpose();
        symmetrize(p);
        Some(nis)
    }

    /// `joseph_update::<N, M>` against the dense factored update on random covariances, for
    /// every position of the selected rows, with and without the gate.
    fn check_joseph_against_dense<const N: usize, const M: usize>(rnd: &mut impl FnMut() -> f64) {
        for trial in 0..40 {
            let l = SMatrix::<f64, N, N>::from_fn(|i, j| if j <= i { rnd() } else { 0.0 });
            let p0 = l * l.transpose() + SMatrix::<f64, N, N>::identity() * 1e-3;
            let scale = if trial % 2 == 0 { 0.1 } else { 100.0 };
            let y = SVector::<f64, M>::from_fn(|_, _| rnd() * scale);
            let r = SMatrix::<f64, M, M>::from_diagonal_element(0.04 + rnd().abs());
            for off in 0..=N - M {
                let mut h = SMatrix::<f64, M, N>::zeros();
                h.fixed_view_mut::<M, M>(0, off)
                    .copy_from(&SMatrix::<f64, M, M>::identity());
                let (mut dx1, mut p1) = (SVector::<f64, N>::zeros(), p0);
                let (mut dx2, mut p2) = (SVector::<f64, N>::zeros(), p0);
                let n1 = joseph_update(&mut dx1, &mut p1, off, &y, &r).unwrap();
                let n2 = joseph_update_dense(&mut dx2, &mut p2, &h, &y, &r).unwrap();
                assert_eq!(n1.to_bits(), n2.to_bits());
                assert!(dx1
                    .iter()
                    .zip(dx2.iter())
                    .all(|(a, b)| a.to_bits() == b.to_bits()));
                // The two forms round differently: to a few ulps of the largest entry.
                let tol = 1e-13 * p0.amax() * nis_scale(n1, M);
                assert!(
                    (p1 - p2).amax() <= tol,
                    "N {N} M {M} trial {trial} off {off}: {:e} > {tol:e}",
                    (p1 - p2).amax()
                );
                assert_eq!(p1, p1.transpose(), "exactly symmetric");
            }
        }
    }

    /// The gate's inflation of `P` (by `NIS/M` beyond the gate) scales the rounding too.
    fn nis_scale(nis: f64, m: usize) -> f64 {
        if m <= GATE.len() && nis > GATE[m - 1] {
            nis / m as f64
        } else {
            1.0
        }
    }

    /// The expanded update is the dense factored one to rounding, with the same gain, step
    /// and NIS bit for bit, at the sizes the filters use (the target's 9 states, the
    /// translation's 15 with 6 or 3 measured, the attitude's 18) and a few others.
    #[test]
    fn structured_joseph_update_is_the_dense_one() {
        let mut rnd = xorshift(0x9e37_79b9_7f4a_7c15_u64);
        check_joseph_against_dense::<9, 3>(&mut rnd);
        check_joseph_against_dense::<15, 6>(&mut rnd);
        check_joseph_against_dense::<15, 3>(&mut rnd);
        check_joseph_against_dense::<18, 3>(&mut rnd);
        check_joseph_against_dense::<4, 1>(&mut rnd);
        check_joseph_against_dense::<5, 5>(&mut rnd);
    }

    /// The expanded covariance update is the factored Joseph form for any gain, not only
    /// the optimal one (where every form agrees): random suboptimal gains at every position
    /// of the selected rows.
    #[test]
    fn expanded_joseph_form_holds_for_any_gain() {
        let mut rnd = xorshift(0x51_7cc1_b727_220a_u64);
        const N: usize = 12;
        const M: usize = 3;
        for trial in 0..30 {
            let l = SMatrix::<f64, N, N>::from_fn(|i, j| if j <= i { rnd() } else { 0.0 });
            let p0 = l * l.transpose();
            let r = SMatrix::<f64, M, M>::from_diagonal_element(0.1 + rnd().abs());
            let k = SMatrix::<f64, N, M>::from_fn(|_, _| rnd());
            for off in 0..=N - M {
                let mut h = SMatrix::<f64, M, N>::zeros();
                h.fixed_view_mut::<M, M>(0, off)
                    .copy_from(&SMatrix::<f64, M, M>::identity());
                let ikh = SMatrix::<f64, N, N>::identity() - k * h;
                let want = ikh * p0 * ikh.transpose() + k * r * k.transpose();
                let pht: SMatrix<f64, N, M> = p0.fixed_columns::<M>(off).into_owned();
                let s = pht.fixed_rows::<M>(off) + r;
                let mut p = p0;
                joseph_covariance(&mut p, &pht, &k, &s);
                let tol = 1e-12 * want.amax();
                assert!(
                    (p - want).amax() <= tol,
                    "trial {trial} off {off}: {:e}",
                    (p - want).amax()
                );
            }
        }
    }

    /// The structured reset is the dense `G P Gᵀ` bit for bit.
    #[test]
    fn leading_block_reset_is_the_dense_product_bit_for_bit() {
        let l = SMatrix::<f64, 9, 9>::from_fn(|i, j| {
            if j <= i {
                ((i * 5 + 3 * j) % 11) as f64 * 0.137 - 0.4
            } else {
                0.0
            }
        });
        let p0 = l * l.transpose();
        let g3 = Matrix3::identity() - 0.5 * crate::math::so3::hat(&Vector3::new(0.03, -0.2, 0.11));
        let mut g = SMatrix::<f64, 9, 9>::identity();
        g.fixed_view_mut::<3, 3>(0, 0).copy_from(&g3);
        let want = g * p0 * g.transpose();
        let mut p = p0;
        reset_leading_block(&mut p, &g3);
        assert!(
            p.iter().zip(want.iter()).all(|(a, b)| a == b),
            "{:e}",
            (p - want).amax()
        );
    }

    /// The reset of a symmetric covariance with only its leading block symmetrized is the
    /// reset with the whole symmetrized, bit for bit, on random covariances and rotations.
    #[test]
    fn symmetric_reset_is_the_whole_symmetrized() {
        let mut rnd = xorshift(0x6a09_e667_f3bc_c908_u64);
        for _ in 0..200 {
            let l = SMatrix::<f64, 18, 18>::from_fn(|i, j| if j <= i { rnd() } else { 0.0 });
            let p0 = l * l.transpose();
            let dth = Vector3::new(rnd(), rnd(), rnd()) * 0.1;
            let g3 = Matrix3::identity() - 0.5 * crate::math::so3::hat(&dth);
            let (mut p1, mut p2) = (p0, p0);
            reset_symmetric(&mut p1, &g3);
            reset_leading_block(&mut p2, &g3);
            symmetrize(&mut p2);
            assert!(p1
                .iter()
                .zip(p2.iter())
                .all(|(a, b)| a.to_bits() == b.to_bits()));
        }
    }

    /// A scalar update against its closed form: `K = P/(P + R)`, `P⁺ = P R/(P + R)`.
    #[test]
    fn joseph_update_is_the_scalar_kalman_update() {
        let mut dx = Vector2::zeros();
        let mut p = SMatrix::<f64, 2, 2>::new(4.0, 1.0, 1.0, 3.0);
        let y = SVector::<f64, 1>::new(2.0);
        let r = SMatrix::<f64, 1, 1>::new(1.0);
        let nis = joseph_update(&mut dx, &mut p, 0, &y, &r).unwrap();
        assert!((nis - 4.0 / 5.0).abs() < 1e-15);
        assert!((dx[0] - 2.0 * 4.0 / 5.0).abs() < 1e-15);
        assert!((dx[1] - 2.0 * 1.0 / 5.0).abs() < 1e-15);
        assert!((p[(0, 0)] - 4.0 / 5.0).abs() < 1e-14);
        assert!((p[(0, 1)] - 1.0 / 5.0).abs() < 1e-14);
        assert!((p[(1, 1)] - (3.0 - 1.0 / 5.0)).abs() < 1e-14);
    }

    /// Beyond the gate the update follows the measurement: with `P = 1`, `R = 1` and
    /// `y = 10` (NIS 50), `P` is inflated to 50 first, so `δx = 10 · 50/51`; below it (`y = 8`,
    /// NIS 32) the update is the plain one, `δx = 4`.
    #[test]
    fn a_gross_innovation_inflates_the_covariance() {
        let r = SMatrix::<f64, 1, 1>::new(1.0);
        let mut dx = SVector::<f64, 1>::zeros();
        let mut p = SMatrix::<f64, 1, 1>::new(1.0);
        let nis = joseph_update(&mut dx, &mut p, 0, &SVector::<f64, 1>::new(10.0), &r).unwrap();
        assert!((nis - 50.0).abs() < 1e-12);
        assert!((dx[0] - 10.0 * 50.0 / 51.0).abs() < 1e-12);
        assert!((p[(0, 0)] - 50.0 / 51.0).abs() < 1e-12);
        let mut dx = SVector::<f64, 1>::zeros();
        let mut p = SMatrix::<f64, 1, 1>::new(1.0);
        let nis = joseph_update(&mut dx, &mut p, 0, &SVector::<f64, 1>::new(8.0), &r).unwrap();
        assert!((nis - 32.0).abs() < 1e-12 && (dx[0] - 4.0).abs() < 1e-12);
    }

    #[test]
    fn sigma_max_is_the_largest_axis() {
        let p = Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, 9.0, 4.0));
        assert!((sigma_max(&p) - 3.0).abs() < 1e-14);
    }

    /// The closed form against nalgebra's symmetric eigensolver (implicit QR) on rotated
    /// spectra `R diag(λ) Rᵀ` over eight decades of scale: separated, near-isotropic, rank
    /// 2, and with the two largest (or all three) eigenvalues equal, where the cube's branch
    /// point costs half the digits (10⁻⁸ allowed there, 10⁻¹³ elsewhere).
    #[test]
    fn closed_form_sigma_max_is_the_eigensolver_one() {
        let mut rnd = xorshift(0x9e37_79b9_7f4a_7c15_u64);
        for trial in 0..20_000 {
            let axis = nalgebra::Vector3::new(rnd(), rnd(), rnd());
            let r: Matrix3<f64> = *crate::math::so3::exp(&(axis * 6.0)).matrix();
            let mut u = || rnd() + 0.5;
            let kind = trial % 5;
            let l = match kind {
                0 => [u(), u(), u()],
                1 => [1.0 + 1e-9 * rnd(), 1.0 + 1e-9 * rnd(), 1.0 + 1e-9 * rnd()],
                2 => [u(), u(), 0.0],
                3 => [1.0, 1.0, u()],
                _ => [1.0, 1.0, 1.0],
            };
            let scale = 10f64.powf(8.0 * rnd());
            let lam = nalgebra::Vector3::new(l[0], l[1], l[2]) * scale;
            let a = r * Matrix3::from_diagonal(&lam) * r.transpose();
            let want = nalgebra::SymmetricEigen::new(0.5 * (a + a.transpose()))
                .eigenvalues
                .max()
                .sqrt();
            let err = (sigma_max(&a) - want).abs() / want;
            let allowed = if kind >= 3 { 1e-8 } else { 1e-13 };
            assert!(err <= allowed, "trial {trial} kind {kind}: {err:e}");
        }
    }
}
