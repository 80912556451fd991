/* Cell fields and outlet profiles as CSV tables and a VTK image for ParaView. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "siloflow/fields_io.h"
#include "siloflow/io.h"

const char *const sf_fields_csv_columns[] = {"x", "y", "phi", "vx", "vy", "kt", "kr", "samples"};
const int sf_fields_csv_column_count = 8;

const char *const sf_profiles_csv_columns[] = {"x",    "phi",   "v",     "vx",     "samples",
                                               "flux", "exits", "v_fit", "phi_fit"};
const int sf_profiles_csv_column_count = 9;

int sf_fields_write_csv(const sf_fields *f, const char *path, char *msg, size_t msg_len)
{
    if (f == NULL || path == NULL) {
        if (msg && msg_len)
            snprintf(msg, msg_len, "fields.csv: missing fields or path");
        return SF_ERR_INVALID;
    }
    const sf_fields_grid *g = sf_fields_get_grid(f);
    size_t n = (size_t)g->nx * (size_t)g->ny;
    double *rows = malloc(n * 8 * sizeof *rows);
    if (rows == NULL) {
        if (msg && msg_len)
            snprintf(msg, msg_len, "%s: out of memory", path);
        return SF_ERR_NOMEM;
    }
    size_t k = 0;
    for (int j = 0; j < g->ny; ++j)
        for (int i = 0; i < g->nx; ++i, ++k) {
            sf_field_cell c;
            sf_fields_cell(f, i, j, &c);
            double *r = rows + 8 * k;
            r[0] = c.x;
            r[1] = c.y;
            r[2] = c.phi;
            r[3] = c.vx;
            r[4] = c.vy;
            r[5] = c.kt;
            r[6] = c.kr;
            r[7] = (double)c.count;
        }
    int st = sf_csv_write_table(path, sf_fields_csv_columns, 8, rows, (int)n, msg, msg_len);
    free(rows);
    return st;
}

/* VTK legacy binary data are big-endian whatever the machine. */
static int put_be_double(FILE *s, double v)
{
    uint64_t u;
    memcpy(&u, &v, sizeof u);
    unsigned char b[8];
    for (int k = 0; k < 8; ++k)
        b[k] = (unsigned char)(u >> (56 - 8 * k));
    return fwrite(b, 1, 8, s) == 8 ? 0 : -1;
}

int sf_fields_write_vtk(const sf_fields *f, const char *path, char *msg, size_t msg_len)
{
    if (f == NULL || path == NULL) {
        if (msg && msg_len)
            snprintf(msg, msg_len, "fields.vtk: missing fields or path");
        return SF_ERR_INVALID;
    }
    const sf_fields_grid *g = sf_fields_get_grid(f);
    sf_atomic_file *af = NULL;
    int st = sf_atomic_open(path, &af, msg, msg_len);
    if (st != SF_OK)
        return st;
    FILE *s = sf_atomic_stream(af);
    long ncell = (long)g->nx * g->ny;
    fprintf(s, "# vtk DataFile Version 3.0\n");
    fprintf(s, "siloflow time-averaged cell fields, lengths in units of d, %ld samples\n",
            sf_fields_samples(f));
    fprintf(s, "BINARY\nDATASET STRUCTURED_POINTS\n");
    fprintf(s, "DIMENSIONS %d %d 1\n", g->nx + 1, g->ny + 1);
    fprintf(s, "ORIGIN %.17g %.17g 0\n", g->x0 / g->d, g->y0 / g->d);
    fprintf(s, "SPACING %.17g %.17g 1\n", g->cell / g->d, g->cell / g->d);
    fprintf(s, "CELL_DATA %ld\n", ncell);
    static const char *const names[6] = {"phi", "vx", "vy", "kt", "kr", "samples"};
    int bad = 0;
    for (int a = 0; a < 6 && !bad; ++a) {
        fprintf(s, "SCALARS %s double 1\nLOOKUP_TABLE default\n", names[a]);
        for (int j = 0; j < g->ny && !bad; ++j)
            for (int i = 0; i < g->nx && !bad; ++i) {
                sf_field_cell c;
                sf_fields_cell(f, i, j, &c);
                const double v[6] = {c.phi, c.vx, c.vy, c.kt, c.kr, (double)c.count};
                bad |= put_be_double(s, v[a]);
            }
        fprintf(s, "\n");
    }
    if (!bad) {
        fprintf(s, "VECTORS velocity double\n");
        for (int j = 0; j < g->ny && !bad; ++j)
            for (int i = 0; i < g->nx && !bad; ++i) {
                sf_field_cell c;
                sf_fields_cell(f, i, j, &c);
                bad |= put_be_double(s, c.vx) | put_be_double(s, c.vy) |
                       put_be_double(s, c.count > 0 ? 0.0 : NAN);
            }
        fprintf(s, "\n");
    }
    if (bad || ferror(s)) {
        sf_atomic_abort(af);
        if (msg && msg_len)
            snprintf(msg, msg_len, "%s: write failed", path);
        return SF_ERR_IO;
    }
    return sf_atomic_commit(af, msg, msg_len);
}

int sf_profiles_write_csv(const sf_profiles *p, const sf_outlet_fit *fit, const char *path,
                          char *msg, size_t msg_len)
{
    if (p == NULL || path == NULL) {
        if (msg && msg_len)
            snprintf(msg, msg_len, "profiles.csv: missing profiles or path");
        return SF_ERR_INVALID;
    }
    int nb = sf_profiles_bin_count(p);
    double *rows = malloc((size_t)nb * 9 * sizeof *rows);
    if (rows == NULL) {
        if (msg && msg_len)
            snprintf(msg, msg_len, "%s: out of memory", path);
        return SF_ERR_NOMEM;
    }
    double D = sf_profiles_aperture_d(p);
    for (int k = 0; k < nb; ++k) {
        sf_profile_bin b;
        sf_profiles_bin(p, k, &b);
        double *r = rows + 9 * k;
        r[0] = b.x;
        r[1] = b.phi;
        r[2] = b.v;
        r[3] = b.vx;
        r[4] = (double)b.count;
        r[5] = b.flux;
        r[6] = (double)b.exits;
        /* x and the aperture both in units of d: the forms depend on 2x/D only */
        r[7] = fit != NULL && fit->velocity_ok ? sf_profile_velocity_model(fit->v0, D, b.x) : NAN;
        r[8] = fit != NULL && fit->phi_ok ? sf_profile_phi_model(fit->phi0, fit->nu, D, b.x) : NAN;
    }
    int st = sf_csv_write_table(path, sf_profiles_csv_columns, 9, rows, nb, msg, msg_len);
    free(rows);
    return st;
}
