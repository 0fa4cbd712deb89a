/*
 * Root finder of the exact segmented beam solver (augerviz.beam), compiled.
 *
 * The mathematics is that of augerviz/beam.py, which documents it and keeps the same
 * characteristic matrix in NumPy for mode shapes: per segment the exact transfer matrix of
 * U'''' + p U'' + (D - mu a^4) U = 0 from the impulse solution (a divided difference over the
 * roots of s^2 + p s + q = 0: real, complex-conjugate or coincident branch, the last by power
 * series); springs as weights w = K/(1+K), v = 1/(1+K) so that K = inf is exact; one block of
 * four unknowns per springed joint; det G(a) with columns scaled to unit 2-norm.
 *
 * Per beam: a scan of det G on a uniform grid in a plus a dense band at each foundation
 * resonance mu a^4 = D (buried modes cluster there), then Brent's method in each bracketed
 * sign change. Compiled because the scan is sequential per beam: in NumPy every grid point
 * costs ~90 array operations, here ~0.3 us.
 *
 * Parameter row of a beam with S segments (all nondimensional, Eq. 5 / Eq. 8 notation):
 *   x[S] D[S] mu[S] p[S] Kh Bh Kt Bt Kj[S-1] Bj[S-1]
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <string.h>

#define MAX_SEG 8
#define MAX_DIM (4 * MAX_SEG)
#define COINCIDENT 1e-4
#define SERIES_TERMS 18
/* Relative width to which a dip of |det| is searched for a hidden pair of roots: a closer
 * pair is reported as a double root. */
#define DIP_XTOL 1e-7

typedef struct {
    int n_seg;
    double x[MAX_SEG], D[MAX_SEG], mu[MAX_SEG], p[MAX_SEG];
    double head[2][4], tip[2][4];
    int n_breaks;
    int brk[MAX_SEG];
    double left[MAX_SEG][4][4], right[MAX_SEG][4][4];
    long evaluations; /* det G calls, for the benchmarks */
} Beam;

static void weights(double k, double *w, double *v) {
    if (isinf(k)) {
        *w = 1.0;
        *v = 0.0;
    } else {
        *w = k / (1.0 + k);
        *v = 1.0 / (1.0 + k);
    }
}

static int beam_from_row(const double *row, int n_seg, Beam *b) {
    const int S = n_seg;
    memset(b, 0, sizeof(*b));
    b->n_seg = S;
    for (int s = 0; s < S; s++) {
        b->x[s] = row[s];
        b->D[s] = row[S + s];
        b->mu[s] = row[2 * S + s];
        b->p[s] = row[3 * S + s];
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
        /* No axial load, above the foundation resonance: s = +-sqrt(-q), the classical
         * cosh/sinh/cos/sin beam functions of Eq. (4), with r = (-q)^(1/4) > 0. */
        const double r = sqrt(half), rx = r * x;
        double sh, ch;
        hyperbolic(rx, &sh, &ch);
        const double sn = sin(rx), cs = cos(rx), ih = 0.5 / half, ir = 1.0 / r;
        g[0] = (sh - sn) * ih * ir;
        g[1] = (ch - cs) * ih;
        g[2] = (sh + sn) * 0.5 * ir;
        g[3] = 0.5 * (ch + cs);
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
static void fundamental(double p, double q, double x, double phi[4][4]) {
    double gs[7];
    impulse(p, q, x, gs);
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
static void carry_rows(Beam *b, int first, int last, double lam, double rows[][4], int m) {
    for (int s = last; s >= first; s--) {
        if (b->x[s] > 0.0) {
            double phi[4][4];
            fundamental(b->p[s], b->D[s] - b->mu[s] * lam, b->x[s], phi);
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
static double determinant(Beam *b, double alpha) {
    b->evaluations++;
    const double lam = alpha * alpha * alpha * alpha;
    const int nb = b->n_breaks + 1, n = 4 * nb;
    if (nb == 1) {
        double tip[2][4];
        memcpy(tip, b->tip, sizeof(tip));
        carry_rows(b, 0, b->n_seg - 1, lam, tip, 2);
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
        carry_rows(b, seg, last, lam, rows, m);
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

/* Brent's method on [a, c] with f(a), f(c) of opposite signs. */
static double brent(Beam *bm, double a, double c, double fa, double fc, double xtol) {
    double b = c, fb = fc, d = c - a, e = c - a; /* interpolate from the first step */
    c = a;
    fc = fa;
    for (int iter = 0; iter < 200; iter++) {
        if ((fb > 0.0) == (fc > 0.0)) {
            c = a;
            fc = fa;
            d = e = b - a;
        }
        if (fabs(fc) < fabs(fb)) {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        const double tol = 2.0 * 2.2e-16 * fabs(b) + 0.5 * xtol * fmax(1.0, fabs(b));
        const double m = 0.5 * (c - b);
        if (fabs(m) <= tol || fb == 0.0) return b;
        if (fabs(e) >= tol && fabs(fa) > fabs(fb)) {
            double p, q, r;
            const double s = fb / fa;
            if (a == c) {
                p = 2.0 * m * s;
                q = 1.0 - s;
            } else {
                q = fa / fc;
                r = fb / fc;
                p = s * (2.0 * m * q * (q - r) - (b - a) * (r - 1.0));
                q = (q - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if (p > 0.0)
                q = -q;
            else
                p = -p;
            if (2.0 * p < fmin(3.0 * m * q - fabs(tol * q), fabs(e * q))) {
                e = d;
                d = p / q;
            } else {
                d = m;
                e = m;
            }
        } else {
            d = m;
            e = m;
        }
        a = b;
        fa = fb;
        b += fabs(d) > tol ? d : (m > 0.0 ? tol : -tol);
        fb = determinant(bm, b);
    }
    return b;
}

/* Scan points in increasing order: a uniform grid in alpha merged with a band around each
 * foundation resonance mu a^4 = D, uniform in the signed embedded wavenumber
 * t = (mu a^4 - D)^(1/4). Next to the resonance the roots of the embedded part are spaced
 * about pi / x in t (near-rigid translation and rotation of the embedded auger, then its
 * buried bending modes), which in alpha crowd into a sliver of width ~ t^4 / (4 a0^3).
 * A band ends where its alpha spacing passes the uniform step. */
#define BASE MAX_SEG

typedef struct {
    double step, max_step, base_next, alpha_max;
    int n_bands;
    double D[MAX_SEG], mu[MAX_SEG], band_step;
    long k[MAX_SEG], k_end[MAX_SEG];
    double next[MAX_SEG]; /* band_point at k, cached: pow is dear */
} Grid;

static double band_point(const Grid *g, int band, long k) {
    const double t = (double)k * g->band_step, t4 = t * t * t * t;
    return pow((g->D[band] + (k < 0 ? -t4 : t4)) / g->mu[band], 0.25);
}

static void grid_init(Grid *g, Beam *b, double step, double max_step, double alpha_max,
                      double band_step) {
    memset(g, 0, sizeof(*g));
    g->step = step;
    g->max_step = max_step;
    g->base_next = 0.5 * step;
    g->alpha_max = alpha_max + 0.5 * step;
    g->band_step = band_step;
    for (int s = 0; s < b->n_seg; s++) {
        const double D = b->D[s], mu = b->mu[s];
        if (!(b->x[s] > 0.0 && D > 0.0 && mu > 0.0)) continue;
        const double a0 = pow(D / mu, 0.25);
        if (!(a0 < alpha_max)) continue;
        int dup = 0;
        for (int k = 0; k < g->n_bands; k++) dup |= g->D[k] == D && g->mu[k] == mu;
        if (dup) continue;
        /* d alpha / dt = t^3 / (mu alpha^3): the band is finer than the grid up to t_max. */
        const double t_max = a0 * cbrt(mu * step / band_step);
        const long n_above = (long)ceil(t_max / band_step);
        /* Below the resonance t^4 < D. */
        const long n_below = (long)fmin(ceil(t_max / band_step), ceil(pow(D, 0.25) / band_step) - 1);
        const int n = g->n_bands++;
        g->D[n] = D;
        g->mu[n] = mu;
        g->k[n] = -n_below;
        g->k_end[n] = n_above + 1;
        g->next[n] = band_point(g, n, g->k[n]);
    }
}

/* The uniform part of the grid adapts its step to the last two values: where the secant
 * through them meets zero far ahead, the next point goes half way there (at most max_step);
 * near a root, and where |det| grows, the step is the base step. */
static void grid_adapt(Grid *g, double a1, double f1, double a2, double f2) {
    const double slope = (f2 - f1) / (a2 - a1);
    double h = g->step;
    if (f2 * slope < 0.0) h = fmin(fmax(-0.5 * f2 / slope, g->step), g->max_step);
    g->base_next = a2 + h;
}

/* Next point, or 0 when the grid is exhausted. */
static int grid_next(Grid *g, double *out) {
    double best = INFINITY;
    int which = -1;
    if (g->base_next <= g->alpha_max) {
        best = g->base_next;
        which = BASE;
    }
    for (int n = 0; n < g->n_bands; n++) {
        if (g->k[n] >= g->k_end[n]) continue;
        if (g->next[n] < best) {
            best = g->next[n];
            which = n;
        }
    }
    if (which < 0) return 0;
    if (which == BASE)
        g->base_next += g->step;
    else if (++g->k[which] < g->k_end[which])
        g->next[which] = band_point(g, which, g->k[which]);
    *out = best;
    return 1;
}

/* Minimise sign(fx) * det on (lo, hi) from x, where |det| has a local minimum without a sign
 * change: Brent's parabolic / golden-section search, stopped as soon as the determinant
 * changes sign (two roots closer than the scan step: returns 1 and the crossing point) or the
 * minimum is located (returns 0, or 2 for a double root: the minimum is zero to rounding). */
static int dip(Beam *bm, double lo, double x, double hi, double fx, double flo, double fhi,
               double *cross, double xtol) {
    const double sgn = fx > 0.0 ? 1.0 : -1.0, golden = 0.3819660112501051;
    double a = lo, b = hi, v = x, w = x, gx = sgn * fx, gv = gx, gw = gx, d = 0.0, e = 0.0;
    for (int iter = 0; iter < 100; iter++) {
        const double xm = 0.5 * (a + b);
        const double tol1 = xtol * fmax(1.0, fabs(x)), tol2 = 2.0 * tol1;
        if (fabs(x - xm) <= tol2 - 0.5 * (b - a)) break;
        if (fabs(e) > tol1) {
            const double r = (x - w) * (gx - gv);
            double q = (x - v) * (gx - gw);
            double p = (x - v) * q - (x - w) * r;
            q = 2.0 * (q - r);
            if (q > 0.0) p = -p;
            q = fabs(q);
            const double e_old = e;
            e = d;
            if (fabs(p) >= fabs(0.5 * q * e_old) || p <= q * (a - x) || p >= q * (b - x)) {
                e = x >= xm ? a - x : b - x;
                d = golden * e;
            } else {
                d = p / q;
                const double u = x + d;
                if (u - a < tol2 || b - u < tol2) d = xm >= x ? tol1 : -tol1;
            }
        } else {
            e = x >= xm ? a - x : b - x;
            d = golden * e;
        }
        const double u = fabs(d) >= tol1 ? x + d : x + (d >= 0.0 ? tol1 : -tol1);
        const double fu = determinant(bm, u), gu = sgn * fu;
        if (gu <= 0.0) {
            *cross = u;
            return 1;
        }
        if (gu <= gx) {
            if (u >= x)
                a = x;
            else
                b = x;
            v = w;
            gv = gw;
            w = x;
            gw = gx;
            x = u;
            gx = gu;
        } else {
            if (u < x)
                a = u;
            else
                b = u;
            if (gu <= gw || w == x) {
                v = w;
                gv = gw;
                w = u;
                gw = gu;
            } else if (gu <= gv || v == x || v == w) {
                v = u;
                gv = gu;
            }
        }
    }
    *cross = x;
    return gx <= 1e-10 * fmax(fabs(flo), fabs(fhi)) ? 2 : 0;
}

typedef struct {
    Beam *beam;
    int n_modes, found;
    double xtol, *out;
} Roots;

static void add_root(Roots *r, double lo, double hi, double flo, double fhi) {
    if (r->found < r->n_modes) r->out[r->found++] = brent(r->beam, lo, hi, flo, fhi, r->xtol);
}

static void beam_roots(Beam *b, int n_modes, double step, double max_step, double band_step,
                       double alpha_max, double xtol, double *out) {
    for (int k = 0; k < n_modes; k++) out[k] = NAN;
    Roots roots = {b, n_modes, 0, xtol, out};
    Grid g;
    grid_init(&g, b, step, max_step, alpha_max, band_step);
    /* The last three scan points: (a0, f0) (a1, f1) (a2, f2); a0 is unset while n < 3. */
    double a0 = 0.0, f0 = 0.0, a1, f1, a2;
    int n = 1;
    if (!grid_next(&g, &a1)) return;
    f1 = determinant(b, a1);
    while (roots.found < n_modes && grid_next(&g, &a2)) {
        if (a2 <= a1) continue;
        const double f2 = determinant(b, a2);
        grid_adapt(&g, a1, f1, a2, f2);
        if (f2 == 0.0 || f1 == 0.0) {
            if (f2 == 0.0) out[roots.found++] = a2;
            n = 1; /* restart the sign reference past an exact zero */
        } else if ((f2 > 0.0) != (f1 > 0.0)) {
            add_root(&roots, a1, a2, f1, f2);
        } else if (n >= 2 && (f0 > 0.0) == (f1 > 0.0) && fabs(f1) < fabs(f0) &&
                   fabs(f1) <= fabs(f2)) {
            double c;
            const int kind = dip(b, a0, a1, a2, f1, f0, f2, &c, DIP_XTOL);
            if (kind == 1) {
                const double fc = determinant(b, c);
                if (c < a1) {
                    add_root(&roots, a0, c, f0, fc);
                    add_root(&roots, c, a1, fc, f1);
                } else {
                    add_root(&roots, a1, c, f1, fc);
                    add_root(&roots, c, a2, fc, f2);
                }
            } else if (kind == 2) {
                for (int k = 0; k < 2 && roots.found < n_modes; k++) out[roots.found++] = c;
            }
        }
        a0 = a1;
        f0 = f1;
        a1 = a2;
        f1 = f2;
        n++;
    }
}

static int check_rows(Py_buffer *buf, int n_seg, Py_ssize_t *rows) {
    const Py_ssize_t width = 4 * n_seg + 4 + 2 * (n_seg - 1);
    if (n_seg < 1 || n_seg > MAX_SEG) {
        PyErr_Format(PyExc_ValueError, "n_segments = %d: must be 1 to %d", n_seg, MAX_SEG);
        return 0;
    }
    if (buf->len % (Py_ssize_t)(width * sizeof(double))) {
        PyErr_SetString(PyExc_ValueError, "parameters: not a whole number of rows");
        return 0;
    }
    *rows = buf->len / (Py_ssize_t)(width * sizeof(double));
    return 1;
}

static PyObject *py_natural_alphas(PyObject *self, PyObject *args) {
    (void)self;
    Py_buffer params, out;
    int n_seg, n_modes;
    double step, max_step, band_step, alpha_max, xtol;
    if (!PyArg_ParseTuple(args, "y*iidddddw*", &params, &n_seg, &n_modes, &step, &max_step,
                          &band_step, &alpha_max, &xtol, &out))
        return NULL;
    Py_ssize_t rows = 0;
    long evaluations = 0;
    int ok = check_rows(&params, n_seg, &rows);
    if (ok && (n_modes < 1 || out.len != rows * n_modes * (Py_ssize_t)sizeof(double))) {
        PyErr_SetString(PyExc_ValueError, "out: must hold rows x n_modes doubles");
        ok = 0;
    }
    if (ok && !(step > 0.0 && max_step >= step && band_step > 0.0 && alpha_max > 0.0 && xtol > 0.0)) {
        PyErr_SetString(PyExc_ValueError, "step, band_step, alpha_max, xtol must be positive, max_step >= step");
        ok = 0;
    }
    if (ok) {
        const double *p = (const double *)params.buf;
        double *o = (double *)out.buf;
        const Py_ssize_t width = 4 * n_seg + 4 + 2 * (n_seg - 1);
        Py_BEGIN_ALLOW_THREADS;
        Beam b;
        for (Py_ssize_t r = 0; r < rows; r++) {
            if (beam_from_row(p + r * width, n_seg, &b)) {
                beam_roots(&b, n_modes, step, max_step, band_step, alpha_max, xtol,
                           o + r * n_modes);
                evaluations += b.evaluations;
            } else {
                for (int k = 0; k < n_modes; k++) o[r * n_modes + k] = NAN;
            }
        }
        Py_END_ALLOW_THREADS;
    }
    PyBuffer_Release(&params);
    PyBuffer_Release(&out);
    if (!ok) return NULL;
    return PyLong_FromLong(evaluations);
}

static PyObject *py_determinant(PyObject *self, PyObject *args) {
    (void)self;
    Py_buffer params, alphas, out;
    int n_seg;
    if (!PyArg_ParseTuple(args, "y*iy*w*", &params, &n_seg, &alphas, &out)) return NULL;
    Py_ssize_t rows = 0;
    int ok = check_rows(&params, n_seg, &rows);
    const Py_ssize_t n_alpha = alphas.len / (Py_ssize_t)sizeof(double);
    if (ok && (rows != 1 || out.len != alphas.len)) {
        PyErr_SetString(PyExc_ValueError, "determinant: one parameter row, out like alphas");
        ok = 0;
    }
    if (ok) {
        Beam b;
        const double *a = (const double *)alphas.buf;
        double *o = (double *)out.buf;
        if (beam_from_row((const double *)params.buf, n_seg, &b))
            for (Py_ssize_t i = 0; i < n_alpha; i++) o[i] = determinant(&b, a[i]);
        else
            for (Py_ssize_t i = 0; i < n_alpha; i++) o[i] = NAN;
    }
    PyBuffer_Release(&params);
    PyBuffer_Release(&alphas);
    PyBuffer_Release(&out);
    if (!ok) return NULL;
    Py_RETURN_NONE;
}

static PyMethodDef methods[] = {
    {"natural_alphas", py_natural_alphas, METH_VARARGS,
     "natural_alphas(params, n_segments, n_modes, step, max_step, band_step, alpha_max, xtol, out): first roots "
     "of det G(alpha) per parameter row, written to out (nan past alpha_max); returns the number of determinant evaluations."},
    {"determinant", py_determinant, METH_VARARGS,
     "determinant(params, n_segments, alphas, out): det G(alpha) of one parameter row, "
     "per-beam blocks, columns scaled to unit 2-norm."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_roots",
                                    "Compiled root finder of augerviz.beam.", -1, methods};

PyMODINIT_FUNC PyInit__roots(void) { return PyModule_Create(&module); }
