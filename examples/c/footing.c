/* Strip footing driven in lockstep from C through the otm C ABI.
 *
 *   footing SCENE.toml [DIVISIONS [T_END [STEPS [MODE]]]]
 *
 * Loads the scene (e.g. examples/scenes/footing_vm.toml) with mesh.divisions = DIVISIONS
 * (default 10), imposes the settlement u = 0.04 (t/T_END)^2 m at STEPS (default 40) communication
 * points up to T_END (default 4 s), and prints the reaction curve as CSV:
 * time [s], settlement [m, positive down], reaction [N/m, whole footing], substeps.
 * MODE "quasi_static" sets solver.mode: every communication step is then one load increment
 * driven to equilibrium (substeps counts its sub-increments), whatever its length in time.
 * It also copies the material point fields once, saves a state and restores it, and checks that
 * bad calls return an error status with a message. Exit status 0 on success. */
#include "otm.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int check(OtmStatus s, const char *what) {
    if (s != OTM_OK) {
        fprintf(stderr, "%s failed (status %d): %s\n", what, (int)s, otm_last_error());
        return 1;
    }
    return 0;
}

/* A call that must fail with `expected` and leave a message. */
static int expect(OtmStatus s, OtmStatus expected, const char *what) {
    if (s != expected || strlen(otm_last_error()) == 0) {
        fprintf(stderr, "%s: status %d, expected %d (message \"%s\")\n", what, (int)s, (int)expected,
                otm_last_error());
        return 1;
    }
    return 0;
}

/* The scene's law u_f (t/t_f)^2 with t_f = T_END (prescribed.0.duration), evaluated as otm
 * evaluates it (the same bits). */
static double settlement(double t, double t_f) { return 0.04 * ((t / t_f) * (t / t_f)); }

/* Communication point k of STEPS up to T_END: k h, the last one T_END itself (as
 * `otm run --cosim-step h` and CoSim::run_scene_law step). */
static double comm_time(int k, int steps, double t_end) {
    double h = t_end / steps;
    return k == steps ? t_end : k * h;
}

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: %s SCENE.toml [DIVISIONS [T_END [STEPS [MODE]]]]\n", argv[0]);
        return 2;
    }
    int divisions = argc > 2 ? atoi(argv[2]) : 10;
    double t_end = argc > 3 ? atof(argv[3]) : 4.0;
    int steps = argc > 4 ? atoi(argv[4]) : 40;
    if (divisions < 1 || steps < 1 || !(t_end > 0.0)) {
        fprintf(stderr, "bad arguments\n");
        return 2;
    }
    const char *mode = argc > 5 ? argv[5] : "dynamic";
    if (strcmp(mode, "dynamic") != 0 && strcmp(mode, "quasi_static") != 0) {
        fprintf(stderr, "MODE must be dynamic or quasi_static\n");
        return 2;
    }
    char overrides[192];
    snprintf(overrides, sizeof overrides,
             "mesh.divisions=%d\nsolver.end_time=%.17g\nprescribed.0.duration=%.17g\nsolver.mode=\"%s\"", divisions,
             t_end, t_end, mode);

    OtmHandle *h = NULL;
    if (check(otm_create_from_file_with(argv[1], overrides, &h), "otm_create_from_file_with")) return 1;
    fprintf(stderr, "otm %s\n", otm_version());

    int bad = 0;
    /* Bad use: a status and a message, and the process goes on. */
    double v = 0.0;
    bad |= expect(otm_set_input(h, "footing.nope", 0.0), OTM_ERR_UNKNOWN_NAME, "unknown input");
    bad |= expect(otm_set_input(h, "footing.settlement", NAN), OTM_ERR_INVALID_VALUE, "NaN input");
    bad |= expect(otm_set_input(h, "footing.settlement", INFINITY), OTM_ERR_INVALID_VALUE, "inf input");
    bad |= expect(otm_get_output(h, "nope", &v), OTM_ERR_UNKNOWN_NAME, "unknown output");
    bad |= expect(otm_get_output(NULL, "footing.reaction", &v), OTM_ERR_NULL_POINTER, "null handle");
    bad |= expect(otm_get_output(h, "footing.reaction", NULL), OTM_ERR_NULL_POINTER, "null out");
    bad |= expect(otm_set_input(h, "\xff\xfe", 0.0), OTM_ERR_INVALID_UTF8, "invalid UTF-8");
    OtmHandle *h2 = h; /* overwritten with NULL on failure */
    bad |= expect(otm_create_from_toml("name = [", &h2), OTM_ERR_SCENE, "bad scene");
    if (h2 != NULL) bad = 1;
    size_t npos = 0;
    if (check(otm_field_len(h, "points.position", &npos), "otm_field_len")) return 1;
    double small[1];
    bad |= expect(otm_copy_field(h, "points.position", small, 1), OTM_ERR_BUFFER_TOO_SHORT, "short buffer");
    bad |= expect(otm_copy_field(h, "points.position", NULL, npos), OTM_ERR_NULL_POINTER, "null buffer");
    char msg[8];
    size_t full = otm_last_error_copy(msg, sizeof msg);
    if (full <= strlen(msg) || strlen(msg) != sizeof msg - 1) bad = 1;
    if (bad) {
        otm_free(h);
        return 1;
    }

    printf("time,settlement,reaction,substeps\n");
    OtmState *saved = NULL;
    double reaction_at_save = 0.0, reaction_after = 0.0;
    for (int k = 1; k <= steps; ++k) {
        double t = comm_time(k, steps, t_end);
        double u = settlement(t, t_end);
        if (check(otm_set_input(h, "footing.settlement", u), "otm_set_input")) goto fail;
        if (check(otm_advance(h, t), "otm_advance")) goto fail;
        double r = 0.0, n = 0.0, now = 0.0;
        if (check(otm_get_output(h, "footing.reaction", &r), "otm_get_output")) goto fail;
        if (check(otm_get_output(h, "solver.substeps", &n), "otm_get_output")) goto fail;
        if (check(otm_time(h, &now), "otm_time")) goto fail;
        printf("%.17g,%.17g,%.17g,%d\n", now, u, r, (int)n);
        if (k == steps / 2) {
            if (check(otm_save_state(h, &saved), "otm_save_state")) goto fail;
            reaction_at_save = r;
        }
        if (k == steps) reaction_after = r;
    }
    if (otm_advance(h, 0.0) != OTM_ERR_TIME_BACKWARDS) {
        fprintf(stderr, "advancing backwards was accepted\n");
        goto fail;
    }

    /* Fields at the end. */
    double *pos = malloc(npos * sizeof *pos);
    size_t np = 0;
    if (pos == NULL || check(otm_field_len(h, "points.plastic_strain", &np), "otm_field_len")) goto fail_pos;
    double *eps = malloc(np * sizeof *eps);
    if (eps == NULL) goto fail_pos;
    if (check(otm_copy_field(h, "points.position", pos, npos), "otm_copy_field") ||
        check(otm_copy_field(h, "points.plastic_strain", eps, np), "otm_copy_field")) {
        free(eps);
        goto fail_pos;
    }
    double emax = 0.0;
    for (size_t i = 0; i < np; ++i) emax = eps[i] > emax ? eps[i] : emax;
    fprintf(stderr, "%zu material points, max plastic strain %.4g\n", np, emax);
    free(eps);
    free(pos);

    /* Restore the mid-run state and advance again: the same numbers. */
    if (saved != NULL) {
        double r = 0.0;
        if (check(otm_restore_state(h, saved), "otm_restore_state")) goto fail;
        if (check(otm_get_output(h, "footing.reaction", &r), "otm_get_output")) goto fail;
        if (r != reaction_at_save) {
            fprintf(stderr, "restored reaction %.17g != saved %.17g\n", r, reaction_at_save);
            goto fail;
        }
        for (int k = steps / 2 + 1; k <= steps; ++k) {
            double t = comm_time(k, steps, t_end);
            if (check(otm_set_input(h, "footing.settlement", settlement(t, t_end)), "otm_set_input")) goto fail;
            if (check(otm_advance(h, t), "otm_advance")) goto fail;
        }
        if (check(otm_get_output(h, "footing.reaction", &r), "otm_get_output")) goto fail;
        if (r != reaction_after) {
            fprintf(stderr, "replayed reaction %.17g != %.17g\n", r, reaction_after);
            goto fail;
        }
        otm_state_free(saved);
    }
    if (check(otm_reset(h), "otm_reset")) goto fail_h;
    otm_free(h);
    return 0;

fail_pos:
    free(pos);
fail:
    otm_state_free(saved);
fail_h:
    otm_free(h);
    return 1;
}
