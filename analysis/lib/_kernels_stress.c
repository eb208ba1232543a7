/* The stress loops: eq. (1), the particle stress, and eqs. (2)-(4), the principal stresses in 2D. */

#include "_kernels.h"

/* ---- eq. (1): particle stress -------------------------------------------- */

static void stress_sum_loop(const double *positions, const double *radii, const double *volumes, const i64 *pairs,
                            const double *forces, const double *points, int has_points, const i64 *wall_particles,
                            const double *wall_forces, const double *wall_points, const double *lengths, Py_ssize_t n,
                            Py_ssize_t d, Py_ssize_t m, Py_ssize_t n_wall, double *total)
{
    const Py_ssize_t dd = d * d;
    double arm_i[MAX_DIM], arm_j[MAX_DIM];
    for (Py_ssize_t c = 0; c < m; c++) {
        const i64 i = pairs[2 * c], j = pairs[2 * c + 1];
        if (has_points && !isnan(points[c * d])) {  /* a NaN row: this contact's point is not given */
            for (Py_ssize_t a = 0; a < d; a++) {
                arm_i[a] = wrap(points[c * d + a] - positions[i * d + a], lengths[a]);
                arm_j[a] = wrap(points[c * d + a] - positions[j * d + a], lengths[a]);
            }
        }
        else {
            double dist2 = 0.0;
            for (Py_ssize_t a = 0; a < d; a++) {
                arm_i[a] = wrap(positions[j * d + a] - positions[i * d + a], lengths[a]);
                dist2 += arm_i[a] * arm_i[a];
            }
            const double dist = sqrt(dist2);
            const double half_overlap = 0.5 * (radii[i] + radii[j] - dist);
            const double scale_i = (radii[i] - half_overlap) / dist;
            const double scale_j = -(radii[j] - half_overlap) / dist;
            for (Py_ssize_t a = 0; a < d; a++) {
                arm_j[a] = arm_i[a] * scale_j;
                arm_i[a] = arm_i[a] * scale_i;
            }
        }
        for (Py_ssize_t a = 0; a < d; a++) {
            const double force = forces[c * d + a];
            for (Py_ssize_t b = 0; b < d; b++) {
                total[i * dd + a * d + b] += force * arm_i[b];
                total[j * dd + a * d + b] -= force * arm_j[b];
            }
        }
    }
    for (Py_ssize_t k = 0; k < n_wall; k++) {
        const i64 p = wall_particles[k];
        for (Py_ssize_t b = 0; b < d; b++) {
            arm_i[b] = wrap(wall_points[k * d + b] - positions[p * d + b], lengths[b]);
        }
        for (Py_ssize_t a = 0; a < d; a++) {
            const double force = wall_forces[k * d + a];
            for (Py_ssize_t b = 0; b < d; b++) {
                total[p * dd + a * d + b] += force * arm_i[b];
            }
        }
    }
    for (Py_ssize_t p = 0; p < n; p++) {
        double *sigma = total + p * dd;
        for (Py_ssize_t a = 0; a < d; a++) {
            sigma[a * d + a] /= volumes[p];
            for (Py_ssize_t b = a + 1; b < d; b++) {
                const double symmetric = 0.5 * (sigma[a * d + b] + sigma[b * d + a]) / volumes[p];
                sigma[a * d + b] = symmetric;
                sigma[b * d + a] = symmetric;
            }
        }
    }
}

static void run_stress_sum(const Value *a, i64 *scratch, Result *result)
{
    (void)scratch;
    (void)result;
    stress_sum_loop(a[0].data, a[1].data, a[2].data, a[3].data, a[4].data, a[5].data, (int)a[6].size, a[7].data,
                    a[8].data, a[9].data, a[10].data, a[11].size, a[12].size, a[13].size, a[14].size, a[15].data);
}

const Kernel forcechains_kernels_stress_sum = {
    .name = "stress_sum", .run = run_stress_sum,
    .doc = "stress_sum(positions, radii, volumes, pairs, forces, points, has_points, wall_particles, wall_forces,\n"
           "           wall_points, lengths, n, d, m, k, total)\n\n"
           "Eq. (1) into `total` (n * d * d float64, zeroed by the caller).",
    .parameters = {{"positions", INPUT, "n*d", F8}, {"radii", INPUT, "n", F8}, {"volumes", INPUT, "n", F8},
                   {"pairs", INPUT, "2*m", I8}, {"forces", INPUT, "m*d", F8},
                   {"points", INPUT, "has_points*m*d", F8}, /* empty without has_points */
                   {"has_points", FLAG}, {"wall_particles", INPUT, "k", I8}, {"wall_forces", INPUT, "k*d", F8},
                   {"wall_points", INPUT, "k*d", F8}, {"lengths", INPUT, "d", F8}, {"n", SIZE}, {"d", DIMENSION},
                   {"m", SIZE}, {"k", SIZE}, {"total", OUTPUT, "n*d*d", F8}},
};

/* ---- eqs. (2)-(4): principal stresses in 2D ---------------------------- */

static void principal_2d_loop(const double *sigma, Py_ssize_t n, double isotropic_tol, double axis_zero_tol,
                              double *sigma1, double *sigma3, double *direction, uint8_t *defined)
{
    for (Py_ssize_t p = 0; p < n; p++) {
        const double s11 = sigma[4 * p], s33 = sigma[4 * p + 3], s13 = sigma[4 * p + 1];
        const double mean = 0.5 * (s11 + s33);
        const double radius = scaled_hypot(0.5 * (s11 - s33), s13);
        sigma1[p] = mean + radius;
        sigma3[p] = mean - radius;
        defined[p] = (sigma1[p] - sigma3[p]) > isotropic_tol * py_max(fabs(sigma1[p]), fabs(sigma3[p]));
        if (!defined[p]) {
            direction[2 * p] = NAN;
            direction[2 * p + 1] = NAN;
            continue;
        }
        /* Eigenvector of sigma3 in the form without cancellation. */
        const double half = 0.5 * (s11 - s33);
        double vx, vy;
        if (half >= 0.0) {
            vx = s13;
            vy = -(half + radius);
        }
        else {
            vx = half - radius;
            vy = s13;
        }
        const double norm = scaled_hypot(vx, vy);
        vx = vx / norm;
        vy = vy / norm;
        if (vx < -axis_zero_tol || (fabs(vx) <= axis_zero_tol && vy < 0.0)) {
            vx = -vx;
            vy = -vy;
        }
        direction[2 * p] = vx + 0.0; /* + 0.0 turns -0.0 into 0.0 */
        direction[2 * p + 1] = vy + 0.0;
    }
}

static void run_principal_2d(const Value *a, i64 *scratch, Result *result)
{
    (void)scratch;
    (void)result;
    principal_2d_loop(a[0].data, a[1].size, a[2].real, a[3].real, a[4].data, a[5].data, a[6].data, a[7].data);
}

const Kernel forcechains_kernels_principal_2d = {
    .name = "principal_2d", .run = run_principal_2d,
    .doc = "principal_2d(sigma, n, isotropic_tol, axis_zero_tol, sigma1, sigma3, direction, defined)\n\n"
           "Eqs. (2)-(4) per particle into the four output buffers.",
    .parameters = {{"sigma", INPUT, "4*n", F8}, {"n", SIZE}, {"isotropic_tol", REAL}, {"axis_zero_tol", REAL},
                   {"sigma1", OUTPUT, "n", F8}, {"sigma3", OUTPUT, "n", F8}, {"direction", OUTPUT, "2*n", F8},
                   {"defined", OUTPUT, "n", B1}},
};
