/*
 * Shared declarations of the compiled root scan of augerviz.models.roots: one beam's nondimensional
 * groups (Eq. 5 / Eq. 8 notation) and its characteristic determinant.
 *
 * Parameter row of a beam with S segments (BeamBatch.nondimensional):
 *   x[S] D[S] mu[S] p[S] Kh Bh Kt Bt Kj[S-1] Bj[S-1]
 */
#ifndef AUGERVIZ_ROOTS_H
#define AUGERVIZ_ROOTS_H

#define MAX_SEG 8
#define MAX_DIM (4 * MAX_SEG)

typedef struct {
    int n_seg;
    double x[MAX_SEG], D[MAX_SEG], mu[MAX_SEG], p[MAX_SEG];
    double mu4[MAX_SEG]; /* mu^(1/4) */
    double head[2][4], tip[2][4];
    int n_breaks;
    int brk[MAX_SEG];
    double left[MAX_SEG][4][4], right[MAX_SEG][4][4];
    double Kh, Bh, Kt, Bt, Kj[MAX_SEG], Bj[MAX_SEG]; /* the springs (inf: fixed) */
    long evaluations; /* det G calls, for the benchmarks */
} Beam;

/* Fill b from a parameter row; 0 if the row has NaN or non-finite segment values. */
int beam_from_row(const double *row, int n_seg, Beam *b);

/* det G(alpha) with columns scaled to unit 2-norm; counts the call in b->evaluations. */
double determinant(Beam *b, double alpha);

/* Transfer matrix of segment s over a length x (a piece of it) at alpha. */
void segment_transfer(const Beam *b, int s, double x, double alpha, double phi[4][4]);

/* Number of natural frequencies below alpha (Wittrick-Williams); -1 if it cannot tell. */
long mode_count(const Beam *b, double alpha);

#endif
