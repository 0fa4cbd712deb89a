/*
 * The compiled root scan of augerviz.models.roots (see Scan and scan_roots there).
 *
 * Per beam: det G (_roots_det.c) is scanned upwards on a uniform grid in alpha and a band at
 * each foundation resonance mu a^4 = D, uniform in the embedded wavenumber; each sign change
 * is refined by Brent's method, each dip of |det G| without one searched for a pair of roots
 * closer than the grid. Compiled because the scan is sequential per beam: in NumPy every
 * grid point costs ~90 array operations, here ~0.15 us.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <string.h>

#include "_roots.h"

/* Relative width to which a dip of |det| is searched for a hidden pair of roots: a closer
 * pair is reported as a double root. */
#define DIP_XTOL 1e-7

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

static void scan(Beam *b, int n_modes, double step, double max_step, double band_step,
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

/* Roots below this relative margin of the last one are counted with it. */
#define COUNT_MARGIN 1e-7
#define REFINEMENTS 3

/* The scan, certified by the Wittrick-Williams count: if fewer roots were found below the
 * last one than the beam has there, the scan is repeated 4, 16 and 64 times finer. */
static void beam_roots(Beam *b, int n_modes, double step, double max_step, double band_step,
                       double alpha_max, double xtol, double *out, long *rescans) {
    for (int level = 0; level <= REFINEMENTS; level++) {
        scan(b, n_modes, step, max_step, band_step, alpha_max, xtol, out);
        int found = 0;
        while (found < n_modes && isfinite(out[found])) found++;
        const double top = found == n_modes ? out[n_modes - 1] * (1.0 + COUNT_MARGIN) : alpha_max;
        const long count = mode_count(b, top);
        if (count < 0 || count <= found) return; /* certified (or the count cannot tell) */
        *rescans += 1;
        step *= 0.25;
        max_step *= 0.25;
        band_step *= 0.25;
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
    long evaluations = 0, rescans = 0;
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
                           o + r * n_modes, &rescans);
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
    return Py_BuildValue("(ll)", evaluations, rescans);
}

static double determinant_at(Beam *b, double alpha) { return determinant(b, alpha); }

static double count_at(Beam *b, double alpha) {
    const long c = mode_count(b, alpha);
    return c < 0 ? NAN : (double)c;
}

/* f(beam, alpha) of one parameter row at each alpha: (params, n_segments, alphas, out). */
static PyObject *at_each_alpha(PyObject *args, const char *name, double (*f)(Beam *, double)) {
    Py_buffer params, alphas, out;
    int n_seg;
    if (!PyArg_ParseTuple(args, "y*iy*w*", &params, &n_seg, &alphas, &out)) return NULL;
    Py_ssize_t rows = 0;
    int ok = check_rows(&params, n_seg, &rows);
    const Py_ssize_t n_alpha = alphas.len / (Py_ssize_t)sizeof(double);
    if (ok && (rows != 1 || out.len != alphas.len)) {
        PyErr_Format(PyExc_ValueError, "%s: one parameter row, out like alphas", name);
        ok = 0;
    }
    if (ok) {
        Beam b;
        const double *a = (const double *)alphas.buf;
        double *o = (double *)out.buf;
        const int valid = beam_from_row((const double *)params.buf, n_seg, &b);
        for (Py_ssize_t i = 0; i < n_alpha; i++) o[i] = valid ? f(&b, a[i]) : NAN;
    }
    PyBuffer_Release(&params);
    PyBuffer_Release(&alphas);
    PyBuffer_Release(&out);
    if (!ok) return NULL;
    Py_RETURN_NONE;
}

/* Natural frequencies below alphas[r] of each parameter row r: (params, n_seg, alphas, out). */
static PyObject *py_mode_counts(PyObject *self, PyObject *args) {
    (void)self;
    Py_buffer params, alphas, out;
    int n_seg;
    if (!PyArg_ParseTuple(args, "y*iy*w*", &params, &n_seg, &alphas, &out)) return NULL;
    Py_ssize_t rows = 0;
    int ok = check_rows(&params, n_seg, &rows);
    if (ok && (alphas.len != rows * (Py_ssize_t)sizeof(double) || out.len != alphas.len)) {
        PyErr_SetString(PyExc_ValueError, "mode_counts: one alpha and one out per row");
        ok = 0;
    }
    if (ok) {
        const Py_ssize_t width = 4 * n_seg + 4 + 2 * (n_seg - 1);
        const double *p = (const double *)params.buf, *a = (const double *)alphas.buf;
        double *o = (double *)out.buf;
        Beam b;
        for (Py_ssize_t r = 0; r < rows; r++)
            o[r] = beam_from_row(p + r * width, n_seg, &b) ? count_at(&b, a[r]) : NAN;
    }
    PyBuffer_Release(&params);
    PyBuffer_Release(&alphas);
    PyBuffer_Release(&out);
    if (!ok) return NULL;
    Py_RETURN_NONE;
}

static PyObject *py_determinant(PyObject *self, PyObject *args) {
    (void)self;
    return at_each_alpha(args, "determinant", determinant_at);
}

static PyObject *py_mode_count(PyObject *self, PyObject *args) {
    (void)self;
    return at_each_alpha(args, "mode_count", count_at);
}

static PyMethodDef methods[] = {
    {"natural_alphas", py_natural_alphas, METH_VARARGS,
     "natural_alphas(params, n_segments, n_modes, step, max_step, band_step, alpha_max, xtol, out): first roots "
     "of det G(alpha) per parameter row, written to out (nan past alpha_max); returns (determinant evaluations, certified rescans)."},
    {"mode_count", py_mode_count, METH_VARARGS,
     "mode_count(params, n_segments, alphas, out): natural frequencies of one parameter row "
     "below each alpha (Wittrick-Williams), nan where it cannot tell."},
    {"mode_counts", py_mode_counts, METH_VARARGS,
     "mode_counts(params, n_segments, alphas, out): natural frequencies of each parameter row "
     "below its own alpha, nan where the count cannot tell."},
    {"determinant", py_determinant, METH_VARARGS,
     "determinant(params, n_segments, alphas, out): det G(alpha) of one parameter row, "
     "per-beam blocks, columns scaled to unit 2-norm."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT,
    .m_name = "_roots",
    .m_doc = "Compiled root scan of augerviz.models.roots.",
    .m_size = -1,
    .m_methods = methods,
};

PyMODINIT_FUNC PyInit__roots(void) { return PyModule_Create(&module); }
