/*
 * siloflow field outputs: the cell fields (fields.h) and outlet profiles (profiles.h) as files.
 *
 *   fields.csv     x,y,phi,vx,vy,kt,kr,samples: one row per cell, bottom row first, left to
 *                  right; x, y the cell centre in units of d; vx, vy in m/s; kt, kr in J;
 *                  samples = (grain, sample) pairs behind vx..kr (empty vx..kr when 0)
 *   fields.vtk     the same on a VTK legacy STRUCTURED_POINTS grid (binary, cell data), for
 *                  ParaView; lengths in units of d
 *   profiles.csv   x,phi,v,vx,samples,flux,exits,v_fit,phi_fit across the outlet
 *   fields_*.png   heat maps with a colour bar, equal aspect, the silo walls and outlet drawn
 *
 * Every file is written atomically (io.h). Functions return SF_OK or a negative sf_status with
 * a message naming the file; nothing here prints.
 */
#ifndef SILOFLOW_FIELDS_IO_H
#define SILOFLOW_FIELDS_IO_H

#include <stddef.h>

#include "siloflow/fields.h"
#include "siloflow/profiles.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Column names of fields.csv, in order. */
extern const char *const sf_fields_csv_columns[];
extern const int sf_fields_csv_column_count;

int sf_fields_write_csv(const sf_fields *f, const char *path, char *msg, size_t msg_len);

/**
 * VTK legacy file (version 3.0, BINARY, big-endian doubles): STRUCTURED_POINTS with
 * (nx + 1) x (ny + 1) x 1 points, origin and spacing in units of d, and CELL_DATA arrays phi,
 * vx, vy, kt, kr, samples (scalars) and velocity (vectors, z = 0). Cells without grains hold
 * NaN in vx..kr and velocity.
 */
int sf_fields_write_vtk(const sf_fields *f, const char *path, char *msg, size_t msg_len);

/** Column names of profiles.csv, in order. */
extern const char *const sf_profiles_csv_columns[];
extern const int sf_profiles_csv_column_count;

/**
 * profiles.csv: per bin across the outlet, x (units of d from the outlet centre), phi, v (mean
 * downward speed, m/s), vx (m/s), samples, flux (kg/(m s)), exits, and the fitted forms
 * v_fit, phi_fit at x (empty when that fit failed; fit may be NULL).
 */
int sf_profiles_write_csv(const sf_profiles *p, const sf_outlet_fit *fit, const char *path,
                          char *msg, size_t msg_len);

/** Which field a heat map shows. */
typedef enum sf_heatmap_field {
    SF_HEATMAP_PHI = 0,
    SF_HEATMAP_VX = 1,
    SF_HEATMAP_VY = 2,
    SF_HEATMAP_KT = 3,
    SF_HEATMAP_KR = 4
} sf_heatmap_field;

#define SF_HEATMAP_FIELD_COUNT 5

/** "phi", "vx", "vy", "kt", "kr" (the file is fields_<name>.png). */
const char *sf_heatmap_field_name(sf_heatmap_field kind);

/** How a heat map is drawn. Start from sf_default_heatmap_def(). */
typedef struct sf_heatmap_def {
    double px_per_d;  /**< pixels per d, 2..100 (10) */
    double y_max;     /**< top of the picture, units of d above the grid's bottom; 0 = the
                           highest row any grain touched, plus one cell */
    double outlet_left, outlet_right; /**< outlet edges at the base, m; equal = no outlet */
    const char *title; /**< line drawn above the map (NULL = the field's name and unit) */
} sf_heatmap_def;

sf_heatmap_def sf_default_heatmap_def(void);

/**
 * Draws one field as a PNG: one square per cell (cells without grains light grey), a colour
 * bar with its unit (diverging and symmetric about 0 for vx, sequential otherwise), axes in
 * units of d, the grid's side walls and base with the outlet gap.
 */
int sf_fields_write_heatmap(const sf_fields *f, sf_heatmap_field kind, const sf_heatmap_def *def,
                            const char *path, char *msg, size_t msg_len);

#ifdef __cplusplus
}
#endif

#endif
