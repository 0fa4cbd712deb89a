/*
 * How many natural frequencies of one beam lie below alpha: the Wittrick-Williams count
 *
 *     J(alpha) = J0 + s{K(alpha)},
 *
 * J0 the natural frequencies of the members with both ends clamped, s{K} the negative
 * eigenvalues of the dynamic stiffness matrix K of the nodal displacements and rotations
 * (U, U') (Sylvester: the negative pivots of its block LDL^T). Members are the segments cut
 * into pieces short enough that no clamped-clamped frequency lies below alpha, so J0 = 0: for
 * a clamped-clamped piece of length h, Rayleigh's quotient of
 *
 *     E = 1/2 int (U''^2 - p U'^2 + (D - mu a^4) U^2)
 *
 * is at least ((1 - p+ h^2 / 4 pi^2) (beta1 / h)^4 + D) / mu, with beta1 = 4.7300 (clamped-
 * clamped beam) and 4 pi^2 / h^2 its buckling load. The piece stiffness comes from the
 * transfer matrix: the end forces conjugate to (U, U') are (U''' + pU', -U'') at the start
 * and (-(U''' + pU'), U'') at the end, the natural conditions of E; springs add to the
 * diagonal, an infinite spring removes its freedom. The count turns the scan's brackets into a
 * certificate: the scan found every root below alpha exactly when J(alpha) says so.
 */
#include <math.h>
#include <string.h>

#include "_roots.h"

#define BETA1 4.730040744862704
#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#define MAX_PIECES 256
/* A segment shorter than this (fraction of L) makes the stiffness matrix too ill-conditioned
 * for its inertia to be trusted: the count then says it cannot tell. */
#define MIN_PIECE 1e-3

/* 4 x 4 dynamic stiffness of a piece, freedoms (U0, U0', U1, U1'); 0 if Phi12 is singular. */
static int piece_stiffness(const Beam *b, int s, double h, double alpha, double k[4][4]) {
    double phi[4][4];
    segment_transfer(b, s, h, alpha, phi);
    const double p = b->p[s];
    const double a = phi[0][2], bb = phi[0][3], c = phi[1][2], d = phi[1][3];
    const double det = a * d - bb * c;
    if (det == 0.0 || !isfinite(det)) return 0;
    for (int col = 0; col < 4; col++) {
        double dof[4] = {0.0, 0.0, 0.0, 0.0};
        dof[col] = 1.0;
        /* y0 = (U0, U0', U0'', U0''') with U(h), U'(h) as asked: Phi12 [y2 y3] = ... */
        const double r0 = dof[2] - phi[0][0] * dof[0] - phi[0][1] * dof[1];
        const double r1 = dof[3] - phi[1][0] * dof[0] - phi[1][1] * dof[1];
        const double y[4] = {dof[0], dof[1], (d * r0 - bb * r1) / det, (a * r1 - c * r0) / det};
        double yh[4];
        for (int i = 0; i < 4; i++)
            yh[i] = phi[i][0] * y[0] + phi[i][1] * y[1] + phi[i][2] * y[2] + phi[i][3] * y[3];
        k[0][col] = y[3] + p * y[1];
        k[1][col] = -y[2];
        k[2][col] = -(yh[3] + p * yh[1]);
        k[3][col] = yh[2];
    }
    return 1;
}

/* Pieces of segment s so that none has a clamped-clamped frequency below lam; -1 if none do. */
static int pieces(const Beam *b, int s, double lam) {
    const double x = b->x[s], pp = fmax(b->p[s], 0.0);
    for (int m = 1; m <= MAX_PIECES; m++) {
        const double h = x / m, soft = 1.0 - pp * h * h / (4.0 * M_PI * M_PI);
        if (soft <= 0.0) continue;
        const double bound = (soft * pow(BETA1 / h, 4) + b->D[s]) / b->mu[s];
        if (bound > lam * (1.0 + 1e-9)) return m;
    }
    return -1;
}

/* Negative eigenvalues of a symmetric n x n (n <= 2) block, which must be nonsingular. */
static int negatives(const double s[2][2], int n, int *singular) {
    if (n == 0) return 0;
    if (n == 1) {
        *singular |= s[0][0] == 0.0;
        return s[0][0] < 0.0;
    }
    const double det = s[0][0] * s[1][1] - s[0][1] * s[1][0];
    *singular |= det == 0.0;
    if (det < 0.0) return 1;
    return s[0][0] + s[1][1] < 0.0 ? 2 : 0;
}

/* A node's freedoms that are not fixed by an infinite spring, and their springs. */
typedef struct {
    int n, index[2];
    double spring[2];
} Node;

static Node node(double k_translational, double k_rotational) {
    Node out = {0, {0, 0}, {0.0, 0.0}};
    const double springs[2] = {k_translational, k_rotational};
    for (int i = 0; i < 2; i++) {
        if (isinf(springs[i])) continue;
        out.index[out.n] = i;
        out.spring[out.n++] = springs[i];
    }
    return out;
}

long mode_count(const Beam *b, double alpha) {
    const double lam = alpha * alpha * alpha * alpha;
    for (int s = 0; s < b->n_seg; s++)
        if (b->x[s] > 0.0 && b->x[s] < MIN_PIECE) return -1;
    /* Block LDL^T along the chain of nodes: S = K_ii - K_i,i-1 S_prev^-1 K_i-1,i. */
    double prev_inv[2][2] = {{0.0, 0.0}, {0.0, 0.0}}, coupling[2][2];
    Node prev = node(b->Kh, b->Bh);
    double diag[2][2] = {{0.0, 0.0}, {0.0, 0.0}};
    for (int i = 0; i < prev.n; i++) diag[i][i] = prev.spring[i];
    long count = 0;
    int singular = 0, have_prev = 0;
    for (int s = 0; s < b->n_seg; s++) {
        const int m = b->x[s] > 0.0 ? pieces(b, s, lam) : 0;
        if (m < 0) return -1;
        for (int piece = 0; piece < m; piece++) {
            double k[4][4];
            if (!piece_stiffness(b, s, b->x[s] / m, alpha, k)) return -1;
            const int last_piece = piece == m - 1;
            Node next = {2, {0, 1}, {0.0, 0.0}};
            /* A joint's springs act at the node ending its segment; the bit's, at the end. */
            if (last_piece && s < b->n_seg - 1) next = node(b->Kj[s], b->Bj[s]);
            /* Close the previous node: its block is complete once this piece is added. */
            for (int i = 0; i < prev.n; i++)
                for (int j = 0; j < prev.n; j++) diag[i][j] += k[prev.index[i]][prev.index[j]];
            double S[2][2];
            memcpy(S, diag, sizeof(S));
            if (have_prev) {
                /* S -= C^T prev_inv C, C the coupling of the node before to this one. */
                for (int i = 0; i < prev.n; i++)
                    for (int j = 0; j < prev.n; j++) {
                        double acc = 0.0;
                        for (int u = 0; u < 2; u++)
                            for (int v = 0; v < 2; v++)
                                acc += coupling[u][i] * prev_inv[u][v] * coupling[v][j];
                        S[i][j] -= acc;
                    }
            }
            count += negatives(S, prev.n, &singular);
            /* Invert S for the next step and keep this piece's coupling to the next node. */
            memset(prev_inv, 0, sizeof(prev_inv));
            if (prev.n == 1) {
                prev_inv[0][0] = 1.0 / S[0][0];
            } else if (prev.n == 2) {
                const double det = S[0][0] * S[1][1] - S[0][1] * S[1][0];
                prev_inv[0][0] = S[1][1] / det;
                prev_inv[1][1] = S[0][0] / det;
                prev_inv[0][1] = -S[0][1] / det;
                prev_inv[1][0] = -S[1][0] / det;
            }
            memset(coupling, 0, sizeof(coupling));
            for (int i = 0; i < prev.n; i++)
                for (int j = 0; j < next.n; j++)
                    coupling[i][j] = k[prev.index[i]][2 + next.index[j]];
            memset(diag, 0, sizeof(diag));
            for (int i = 0; i < next.n; i++)
                for (int j = 0; j < next.n; j++) diag[i][j] = k[2 + next.index[i]][2 + next.index[j]];
            for (int i = 0; i < next.n; i++) diag[i][i] += next.spring[i];
            prev = next;
            have_prev = 1;
        }
        if (m == 0 && s < b->n_seg - 1) {
            /* A zero-length segment: its joint's springs act at the current node. */
            const Node joint = node(b->Kj[s], b->Bj[s]);
            if (joint.n < 2) return -1; /* a fixed joint on an empty segment: left alone */
            for (int i = 0; i < prev.n; i++) diag[i][i] += joint.spring[prev.index[i]];
        }
    }
    if (!have_prev) return -1;
    /* The bit: its springs on the last node; an infinite one removes that freedom. */
    const double tip[2] = {b->Kt, b->Bt};
    int keep[2], n_keep = 0;
    for (int i = 0; i < prev.n; i++)
        if (!isinf(tip[prev.index[i]])) keep[n_keep++] = i;
    double S[2][2] = {{0.0, 0.0}, {0.0, 0.0}};
    for (int a = 0; a < n_keep; a++) {
        const int i = keep[a];
        for (int c = 0; c < n_keep; c++) {
            const int j = keep[c];
            double acc = 0.0;
            for (int u = 0; u < 2; u++)
                for (int v = 0; v < 2; v++) acc += coupling[u][i] * prev_inv[u][v] * coupling[v][j];
            S[a][c] = diag[i][j] - acc;
        }
        S[a][a] += tip[prev.index[i]];
    }
    count += negatives(S, n_keep, &singular);
    return singular ? -1 : count;
}
