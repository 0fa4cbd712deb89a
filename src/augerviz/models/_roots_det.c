/*
 * The characteristic determinant of one beam, as augerviz.models.characteristic builds it in NumPy
 * (a test checks them value for value): per segment the exact transfer matrix of
 * U'''' + p U'' + (D - mu a^4) U = 0 from the impulse solution (augerviz.models.transfer: a divided
 * difference over the roots of s^2 + p s + q = 0, real, complex-conjugate or coincident, the
 * last by power series); springs as weights w = K/(1+K), v = 1/(1+K) so that K = inf is exact;
 * one block of four unknowns per springed joint; columns scaled to unit 2-norm.
 */
#include <math.h>
#include <string.h>

#include "_roots.h"

#define COINCIDENT 1e-4
#define SERIES_TERMS 18

static void weights(double k, double *w, double *v) {
    if (isinf(k)) {
        *w = 1.0;
        *v = 0.0;
    } else {
        *w = k / (1.0 + k);
        *v = 1.0 / (1.0 + k);
    }
}

int beam_from_row(const double *row, int n_seg, Beam *b) {
    const int S = n_seg;
    memset(b, 0, sizeof(*b));
    b->n_seg = S;
    for (int s = 0; s < S; s++) {
        b->x[s] = row[s];
        b->D[s] = row[S + s];
        b->mu[s] = row[2 * S + s];
        b->p[s] = row[3 * S + s];
        b->mu4[s] = b->mu[s] > 0.0 ? sqrt(sqrt(b->mu[s])) : 0.0;
    }
    const double *r = row + 4 * S;
    for (int i = 0; i < 4 + 2 * (S - 1); i++) {
        if (isnan(r[i])) return 0;
    }
    for (int i = 0; i < 4 * S; i++) {
        if (!isfinite(row[i])) return 0;
    }
    double w, v, wb, vb;
    weights(r[0], &w, &v);
    weights(r[1], &wb, &vb);
    b->head[0][0] = w;
    b->head[0][1] = v * b->p[0];
    b->head[0][3] = v;
    b->head[1][1] = -wb;
    b->head[1][2] = vb;
    weights(r[2], &w, &v);
    weights(r[3], &wb, &vb);
    b->tip[0][0] = w;
    b->tip[0][1] = -v * b->p[S - 1];
    b->tip[0][3] = -v;
    b->tip[1][1] = -wb;
    b->tip[1][2] = -vb;
    const double *kj = r + 4, *bj = r + 4 + (S - 1);
    b->Kh = r[0];
    b->Bh = r[1];
    b->Kt = r[2];
    b->Bt = r[3];
    for (int j = 0; j < S - 1; j++) {
        b->Kj[j] = kj[j];
        b->Bj[j] = bj[j];
    }
    for (int j = 0; j < S - 1; j++) {
        if (kj[j] == 0.0 && bj[j] == 0.0) continue;
        const int n = b->n_breaks++;
        b->brk[n] = j;
        weights(kj[j], &w, &v);
        weights(bj[j], &wb, &vb);
        double(*rl)[4] = b->left[n];
        double(*rr)[4] = b->right[n];
        rl[0][0] = -1.0;
        rl[1][1] = -1.0;
        rl[2][1] = -wb;
        rl[2][2] = -vb;
        rl[3][0] = w;
        rl[3][1] = -v * b->p[j];
        rl[3][3] = -v;
        rr[0][0] = 1.0;
        rr[1][1] = 1.0;
        rr[2][2] = vb;
        rr[3][1] = v * b->p[j + 1];
        rr[3][3] = v;
    }
    return 1;
}

static double sinhc(double z) { return fabs(z) < 1e-4 ? 1.0 + z * z / 6.0 : sinh(z) / z; }
static double sinc(double z) { return fabs(z) < 1e-4 ? 1.0 - z * z / 6.0 : sin(z) / z; }

/* sinh and cosh from one exponential where that loses nothing (|z| >= 0.3: the difference
 * e^z - e^-z keeps at least half its leading digit). */
static void hyperbolic(double z, double *sh, double *ch) {
    if (fabs(z) < 0.3) {
        *sh = sinh(z);
        *ch = cosh(z);
    } else {
        const double e = exp(z), ei = 1.0 / e;
        *sh = 0.5 * (e - ei);
        *ch = 0.5 * (e + ei);
    }
}

/* sinh(sqrt(s) x)/sqrt(s) and cosh(sqrt(s) x) for a real s of either sign. */
static void real_root_terms(double s, double x, double *S, double *C) {
    const double rx = sqrt(fabs(s)) * x;
    if (s >= 0.0) {
        *S = sinhc(rx) * x;
        *C = cosh(rx);
    } else {
        *S = sinc(rx) * x;
        *C = cos(rx);
    }
}

/* No axial load, above the foundation resonance: s = +-sqrt(-q), the classical
 * cosh/sinh/cos/sin beam functions of Eq. (4), with r = (-q)^(1/4) > 0. */
static void classical(double r, double x, double g[4]) {
    const double half = r * r, rx = r * x;
    double sh, ch;
    hyperbolic(rx, &sh, &ch);
    const double sn = sin(rx), cs = cos(rx), ih = 0.5 / half, ir = 1.0 / r;
    g[0] = (sh - sn) * ih * ir;
    g[1] = (ch - cs) * ih;
    g[2] = (sh + sn) * 0.5 * ir;
    g[3] = 0.5 * (ch + cs);
}

/* g, g', g'', g''' of U'''' + pU'' + qU = 0 with g(0) = g'(0) = g''(0) = 0, g'''(0) = 1. */
static void impulse(double p, double q, double x, double g[4]) {
    const double disc2 = p * p - 4.0 * q;
    const double half = 0.5 * sqrt(fabs(disc2));
    /* max |s_i| of either branch; without axial load |s_1| = |s_2| = half */
    const double mod = p == 0.0 ? half : sqrt(0.25 * p * p + fabs(0.25 * disc2));
    if (2.0 * half < COINCIDENT * (1.0 + mod)) {
        const double radius = sqrt(p * p + 4.0 * fabs(q)) * x * x;
        const int n = SERIES_TERMS + (int)(3.0 * sqrt(radius));
        double h_prev = 0.0, h = 1.0, t_odd = x, t_even = 1.0;
        g[0] = g[1] = g[2] = g[3] = 0.0;
        for (int k = 1; k <= n; k++) {
            const double t_even_next = t_odd * x / (2 * k);
            const double t_odd_next = t_even_next * x / (2 * k + 1);
            g[0] += t_odd_next * h;
            g[1] += t_even_next * h;
            g[2] += t_odd * h;
            g[3] += t_even * h;
            const double h_next = -p * h - q * h_prev;
            h_prev = h;
            h = h_next;
            t_odd = t_odd_next;
            t_even = t_even_next;
        }
    } else if (disc2 >= 0.0 && p == 0.0) {
        classical(sqrt(half), x, g);
    } else if (disc2 >= 0.0) {
        const double s1 = -0.5 * p + half, s2 = -0.5 * p - half;
        double S1, C1, S2, C2;
        real_root_terms(s1, x, &S1, &C1);
        real_root_terms(s2, x, &S2, &C2);
        const double inv = 0.5 / half;
        g[0] = (S1 - S2) * inv;
        g[1] = (C1 - C2) * inv;
        g[2] = (s1 * S1 - s2 * S2) * inv;
        g[3] = (s1 * C1 - s2 * C2) * inv;
    } else {
        /* s1 = a + ib, sqrt(s1) = u + iv; f[s1, conj s1] = Im f(s1) / b. */
        const double a = -0.5 * p, b = half, m = mod;
        const double u = sqrt(0.5 * (m + a));
        const double v = p == 0.0 ? u : sqrt(fmax(0.5 * (m - a), 0.0));
        double shu, chu;
        hyperbolic(u * x, &shu, &chu);
        const double sv = sin(v * x), cv = cos(v * x), ib = 1.0 / b;
        const double uc = u * chu * sv, vs = v * shu * cv, ss = shu * sv * ib;
        g[0] = (uc - vs) * ib / m;
        g[1] = ss;
        g[2] = (uc + vs) * ib;
        g[3] = a * ss + chu * cv;
    }
}

/* Transfer matrix Phi(x) of the state (U, U', U'', U'''); Phi[i][j] = g^(i+3-j) plus the
 * axial-load terms in columns 0 and 1. */
static void fundamental_from(const double g[4], double p, double q, double phi[4][4]) {
    double gs[7] = {g[0], g[1], g[2], g[3], 0.0, 0.0, 0.0};
    gs[4] = -p * gs[2] - q * gs[0];
    gs[5] = -p * gs[3] - q * gs[1];
    gs[6] = -p * gs[4] - q * gs[2];
    for (int i = 0; i < 4; i++) {
        for (int j = 0; j < 4; j++) phi[i][j] = gs[i + 3 - j];
        phi[i][1] += p * gs[i];
        phi[i][0] += p * gs[i + 1];
    }
}

/* rows (m x 4) <- rows * phi, in place. */
static void rows_times(double rows[][4], int m, const double phi[4][4]) {
    for (int i = 0; i < m; i++) {
        const double r0 = rows[i][0], r1 = rows[i][1], r2 = rows[i][2], r3 = rows[i][3];
        for (int j = 0; j < 4; j++)
            rows[i][j] = r0 * phi[0][j] + r1 * phi[1][j] + r2 * phi[2][j] + r3 * phi[3][j];
    }
}

/* det of an n x n row-major matrix (destroyed) by LU with partial pivoting, with column j
 * scaled by inv_norm[j]. Partial pivoting compares entries of one column, so the scaling can
 * be applied to the pivots instead of the matrix. */
static double lu_det(double *m, int n, const double *inv_norm) {
    double det = 1.0;
    for (int k = 0; k < n; k++) {
        int piv = k;
        double best = fabs(m[k * n + k]);
        for (int i = k + 1; i < n; i++) {
            const double c = fabs(m[i * n + k]);
            if (c > best) {
                best = c;
                piv = i;
            }
        }
        if (best == 0.0) return 0.0;
        if (piv != k) {
            for (int j = k; j < n; j++) {
                const double t = m[k * n + j];
                m[k * n + j] = m[piv * n + j];
                m[piv * n + j] = t;
            }
            det = -det;
        }
        const double pivot = m[k * n + k];
        det *= pivot * inv_norm[k];
        for (int i = k + 1; i < n; i++) {
            const double f = m[i * n + k] / pivot;
            if (f == 0.0) continue;
            for (int j = k + 1; j < n; j++) m[i * n + j] -= f * m[k * n + j];
        }
    }
    return det;
}

/* det [h; r] of two rows h (2 x 4) over two rows r (2 x 4): Laplace expansion along h. */
static double det_2x2_blocks(const double h[2][4], const double r[2][4]) {
    static const int pairs[6][4] = {{0, 1, 2, 3}, {0, 2, 1, 3}, {0, 3, 1, 2},
                                    {1, 2, 0, 3}, {1, 3, 0, 2}, {2, 3, 0, 1}};
    static const double sign[6] = {1.0, -1.0, 1.0, 1.0, -1.0, 1.0};
    double det = 0.0;
    for (int k = 0; k < 6; k++) {
        const int a = pairs[k][0], b = pairs[k][1], c = pairs[k][2], d = pairs[k][3];
        const double mh = h[0][a] * h[1][b] - h[0][b] * h[1][a];
        if (mh == 0.0) continue;
        det += sign[k] * mh * (r[0][c] * r[1][d] - r[0][d] * r[1][c]);
    }
    return det;
}

/* One block's conditions carried back to the block's start state: rows (m x 4) times the
 * transfer matrices of segments last .. first, with the plain joints between them. */
void segment_transfer(const Beam *b, int s, double x, double alpha, double phi[4][4]) {
    const double lam = alpha * alpha * alpha * alpha;
    const double p = b->p[s], q = b->D[s] - b->mu[s] * lam;
    const double r = b->mu4[s] * alpha; /* (-q)^(1/4) of a free segment */
    double g[4];
    if (p == 0.0 && b->D[s] == 0.0 && 2.0 * r * r >= COINCIDENT * (1.0 + r * r))
        classical(r, x, g); /* the free part, without a square root */
    else
        impulse(p, q, x, g);
    fundamental_from(g, p, q, phi);
}

static void carry_rows(Beam *b, int first, int last, double alpha, double rows[][4], int m) {
    for (int s = last; s >= first; s--) {
        if (b->x[s] > 0.0) {
            double phi[4][4];
            segment_transfer(b, s, b->x[s], alpha, phi);
            rows_times(rows, m, phi);
        }
        if (s > first && b->p[s - 1] != b->p[s]) {
            /* Plain joint, Eq. (9): the shear U'''+pU' is continuous, J = I + dp e_3 e_1^T. */
            const double dp = b->p[s - 1] - b->p[s];
            for (int i = 0; i < m; i++) rows[i][1] += dp * rows[i][3];
        }
    }
}

/* det G(alpha), columns scaled to unit 2-norm (positive, smooth in alpha: the zeros stay). */
double determinant(Beam *b, double alpha) {
    b->evaluations++;
    const int nb = b->n_breaks + 1, n = 4 * nb;
    if (nb == 1) {
        double tip[2][4];
        memcpy(tip, b->tip, sizeof(tip));
        carry_rows(b, 0, b->n_seg - 1, alpha, tip, 2);
        double scale = 1.0;
        for (int j = 0; j < 4; j++) {
            const double ss = b->head[0][j] * b->head[0][j] + b->head[1][j] * b->head[1][j] +
                              tip[0][j] * tip[0][j] + tip[1][j] * tip[1][j];
            if (ss > 0.0) scale *= ss;
        }
        return det_2x2_blocks(b->head, tip) / sqrt(scale);
    }
    double G[MAX_DIM * MAX_DIM], inv_norm[MAX_DIM];
    memset(G, 0, sizeof(double) * n * n);
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 4; j++) G[i * n + j] = b->head[i][j];
    int row = 2, seg = 0;
    for (int blk = 0; blk < nb; blk++) {
        const int inner = blk < b->n_breaks;
        const int last = inner ? b->brk[blk] : b->n_seg - 1, m = inner ? 4 : 2;
        double rows[4][4];
        memcpy(rows, inner ? b->left[blk] : b->tip, sizeof(double) * 4 * m);
        carry_rows(b, seg, last, alpha, rows, m);
        const int col = 4 * blk;
        for (int i = 0; i < m; i++) {
            for (int j = 0; j < 4; j++) {
                G[(row + i) * n + col + j] = rows[i][j];
                if (inner) G[(row + i) * n + col + 4 + j] = b->right[blk][i][j];
            }
        }
        row += m;
        seg = last + 1;
    }
    for (int j = 0; j < n; j++) {
        double ss = 0.0;
        for (int i = 0; i < n; i++) ss += G[i * n + j] * G[i * n + j];
        inv_norm[j] = ss > 0.0 ? 1.0 / sqrt(ss) : 1.0;
    }
    return lu_det(G, n, inv_norm);
}
