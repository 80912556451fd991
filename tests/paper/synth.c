/* A synthetic study folder: rates that follow the Beverloo law with known C and k. */
#include "synth.h"

#include <cairo.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <stdbool.h>
#include <sys/stat.h>
#include <unistd.h>

#include "siloflow/config.h"
#include "siloflow/run_record.h"

const char *const synth_shapes[5] = {"disk", "triangle", "square", "pentagon", "hexagon"};
const double synth_C[5] = {0.92, 0.70, 0.50, 0.61, 0.82};
const double synth_k[5] = {2.01, 2.30, 2.50, 2.09, 2.77};

static const double rho = 0.01, g = 9.81, d = 1.0;

double synth_rate_scale(void) { return rho * sqrt(g) * pow(d, 1.5); }

/* Deterministic scatter in [-1, 1]. */
static double wobble(unsigned *state)
{
    *state = *state * 1664525u + 1013904223u;
    return ((*state >> 8) & 0xffff) / 32767.5 - 1.0;
}

static int mk(const char *path)
{
    return (mkdir(path, 0777) == 0 || access(path, F_OK) == 0) ? 0 : -1;
}

/* Grain area per size matching (same rules as the silo model), m^2, for particle rates. */
static double grain_area(int shape, const char *match)
{
    if (shape == 0)
        return M_PI * 0.25;
    int n = shape + 2;
    double R;
    if (strcmp(match, "circumradius") == 0)
        R = 0.5;
    else if (strcmp(match, "perimeter") == 0)
        R = M_PI / (n * 2.0 * sin(M_PI / n));
    else if (strcmp(match, "side") == 0)
        R = 1.0 / (2.0 * sin(M_PI / n));
    else
        R = sqrt(M_PI * 0.25 / (0.5 * n * sin(2 * M_PI / n)));
    return 0.5 * n * R * R * sin(2 * M_PI / n);
}

static int write_run(const char *dir, int shape, const char *match, double mu, double D, int r,
                     int clogged, char *msg, size_t len)
{
    char name[256], path[1200];
    snprintf(name, sizeof name, "%s/runs/%s_%s_mu%g_D%g_r%03d", dir, synth_shapes[shape], match,
             mu, D, r);
    if (mk(name) != 0) {
        snprintf(msg, len, "cannot create %s", name);
        return -1;
    }
    sf_config c;
    sf_config_default(&c);
    char v[64], err[512];
    int rc = sf_config_set_value(&c, "grains.shape", synth_shapes[shape], NULL, err, sizeof err);
    rc |= sf_config_set_value(&c, "grains.size_match", match, NULL, err, sizeof err);
    snprintf(v, sizeof v, "%g", mu);
    rc |= sf_config_set_value(&c, "grains.friction", v, NULL, err, sizeof err);
    snprintf(v, sizeof v, "%g", D);
    rc |= sf_config_set_value(&c, "silo.aperture", v, NULL, err, sizeof err);
    snprintf(v, sizeof v, "%d", 1000 + r);
    rc |= sf_config_set_value(&c, "run.seed", v, NULL, err, sizeof err);
    if (rc != 0) {
        snprintf(msg, len, "config: %s", err);
        return -1;
    }
    char *ini = sf_config_to_ini(&c);
    snprintf(path, sizeof path, "%s/config.ini", name);
    FILE *f = fopen(path, "w");
    if (!f || !ini) {
        free(ini);
        if (f)
            fclose(f);
        snprintf(msg, len, "cannot write %s", path);
        return -1;
    }
    fputs(ini, f);
    fclose(f);
    free(ini);
    snprintf(path, sizeof path, "%s/summary.json", name);
    sf_run_record rec;
    sf_run_record_init(&rec);
    rec.end = clogged ? SF_END_CLOGGED : SF_END_COMPLETED;
    rec.flow.status = clogged ? SF_FLOW_NOT_MEASURED : SF_FLOW_OK;
    rec.seed = (uint64_t)(1000 + r);
    rec.wall_seconds = 1.5;
    snprintf(rec.version, sizeof rec.version, "0.1.0");
    snprintf(rec.engine, sizeof rec.engine, "native");
    int wrc = sf_run_record_write(path, &rec, msg, len);
    sf_run_record_free(&rec);
    if (wrc != SF_OK)
        return -1;

    /* Fields for the maps of Figures 4 to 6: a dilated, fast region above the outlet. */
    if (D == 10 && mu == 0.5 && strcmp(match, "area") == 0 && shape <= 1 && !clogged) {
        snprintf(path, sizeof path, "%s/fields.csv", name);
        f = fopen(path, "w");
        if (!f) {
            snprintf(msg, len, "cannot write %s", path);
            return -1;
        }
        fprintf(f, "x,y,phi,vx,vy,kt,kr,samples\n");
        for (int j = 0; j < 200; j++)
            for (int i = 0; i < 20; i++) {
                double x = -9.5 + i, y = 0.5 + j, rr = sqrt(x * x + y * y);
                int samples = y < 80 ? 100 + 10 * r : 0;
                double phi = y < 80 ? (0.84 - 0.06 * shape) - 0.3 * exp(-rr / 6) : 0.0;
                if (samples == 0)
                    fprintf(f, "%g,%g,%.6g,,,,,0\n", x, y, phi);
                else
                    fprintf(f, "%g,%g,%.6g,%.6g,%.6g,%.6g,%.6g,%d\n", x, y, phi,
                            -x / (rr + 1) * exp(-rr / 8), -2.0 * exp(-rr / 8),
                            0.01 * exp(-rr / 6), 0.001 * exp(-rr / (3 - shape)), samples);
            }
        fclose(f);
    }
    if (D == 10 && mu == 0.5 && strcmp(match, "area") == 0 && shape <= 2 && r == 0) {
        cairo_surface_t *s = cairo_image_surface_create(CAIRO_FORMAT_RGB24, 180, 600);
        cairo_t *cr = cairo_create(s);
        cairo_set_source_rgb(cr, 1, 1, 1);
        cairo_paint(cr);
        for (int k = 0; k < 300; k++) {
            double px = 10 + (k % 20) * 8, py = 590 - (k / 20) * 8 - 60;
            cairo_set_source_rgb(cr, 0.2 + 0.002 * k, 0.3, 0.8 - 0.002 * k);
            if (shape == 0)
                cairo_arc(cr, px, py, 4, 0, 2 * M_PI);
            else
                cairo_rectangle(cr, px - 3.5, py - 3.5, 7, 7);
            cairo_fill(cr);
        }
        cairo_destroy(cr);
        snprintf(path, sizeof path, "%s/snapshot_mid.png", name);
        cairo_status_t st = cairo_surface_write_to_png(s, path);
        cairo_surface_destroy(s);
        if (st != CAIRO_STATUS_SUCCESS) {
            snprintf(msg, len, "cannot write %s", path);
            return -1;
        }
        /* The same grains as outlines (io.h: sf_snapshot_write_grains' format). */
        snprintf(path, sizeof path, "%s/snapshot_mid.csv", name);
        f = fopen(path, "w");
        if (!f) {
            snprintf(msg, len, "cannot write %s", path);
            return -1;
        }
        fprintf(f, "grain,sides,speed,x,y,r\n");
        const int sides = shape == 0 ? 0 : shape + 2;
        for (int k = 0; k < 300; k++) {
            double x = -9.5 + k % 20, y = 0.5 + k / 20, v = 0.02 * k;
            if (sides == 0)
                fprintf(f, "%d,0,%g,%g,%g,0.45\n", k, v, x, y);
            for (int i = 0; i < sides; i++)
                fprintf(f, "%d,%d,%g,%.6f,%.6f,\n", k, sides, v,
                        x + 0.5 * cos(2 * M_PI * i / sides + 0.3),
                        y + 0.5 * sin(2 * M_PI * i / sides + 0.3));
        }
        fclose(f);
    }
    return 0;
}

int synth_study(const char *dir, double noise, char *msg, size_t len)
{
    char path[1200];
    snprintf(path, sizeof path, "%s/runs", dir);
    if (mk(dir) != 0 || mk(path) != 0) {
        snprintf(msg, len, "cannot create %s", path);
        return -1;
    }
    snprintf(path, sizeof path, "%s/table.csv", dir);
    FILE *f = fopen(path, "w");
    if (!f) {
        snprintf(msg, len, "cannot write %s", path);
        return -1;
    }
    fprintf(f, "shape,size_match,friction,aperture,runs,clogged,failed,averaged,mass_rate,"
               "mass_rate_stderr,particle_rate,particle_rate_stderr,mass_rate_dimensionless,"
               "mass_rate_dimensionless_stderr\n");
    static const char *const matches[4] = {"area", "circumradius", "perimeter", "side"};
    static const double mus[3] = {0.1, 0.5, 1.0};
    unsigned state = 12345u;
    const double scale = synth_rate_scale();
    int rc = 0;
    for (int s = 0; s < 5 && rc == 0; s++)
        for (int m = 0; m < 4 && rc == 0; m++) {
            if (m == 3 && s != 1)
                continue; /* side = d: triangles only, as in Figure 7 */
            if (m > 0 && s == 0)
                continue; /* a disk is the same grain under every rule */
            for (int q = 0; q < 3 && rc == 0; q++) {
                if (m > 0 && q != 1)
                    continue;
                for (int D = 5; D <= 10 && rc == 0; D++) {
                    /* Friction lowers the rate a little, as in the paper's Figure 3. */
                    double C = synth_C[s] * (1.0 + 0.15 * (0.5 - mus[q]));
                    double dim = C * pow(D - synth_k[s], 1.5);
                    dim *= 1.0 + noise * wobble(&state);
                    double err = noise > 0 ? noise * dim : 0.01 * dim;
                    double mass = grain_area(s, matches[m]) * rho;
                    bool clog = s == 2 && D <= 6;
                    if (clog)
                        fprintf(f, "%s,%s,%g,%d,3,3,0,0,,,,,,\n", synth_shapes[s], matches[m],
                                mus[q], D);
                    else
                        fprintf(f, "%s,%s,%g,%d,3,0,0,3,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g\n",
                                synth_shapes[s], matches[m], mus[q], D, dim * scale, err * scale,
                                dim * scale / mass, err * scale / mass, dim, err);
                    if (m == 0 && q == 1)
                        for (int r = 0; r < 3 && rc == 0; r++)
                            rc = write_run(dir, s, matches[m], mus[q], D, r, clog, msg, len);
                }
            }
        }
    fclose(f);
    return rc;
}
