// Strip footing driven in lockstep from C++ through the otm C ABI, behind a RAII wrapper.
//
//   footing_cpp SCENE.toml [DIVISIONS [T_END [STEPS]]]
//
// Same run and CSV as examples/c/footing.c: time [s], settlement [m, positive down],
// reaction [N/m, whole footing], substeps; the settlement is u = 0.04 (t/4)^2 m.
#include "otm.h"

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace otm {

/// An otm call failed: the status and the library's message.
class Error : public std::runtime_error {
  public:
    Error(OtmStatus status, const std::string &what)
        : std::runtime_error(what + ": " + otm_last_error()), status_(status) {}
    OtmStatus status() const { return status_; }

  private:
    OtmStatus status_;
};

inline void check(OtmStatus s, const char *what) {
    if (s != OTM_OK) throw Error(s, what);
}

/// A saved state; frees itself.
class State {
  public:
    explicit State(OtmState *s) : s_(s, &otm_state_free) {}
    const OtmState *get() const { return s_.get(); }

  private:
    std::unique_ptr<OtmState, void (*)(OtmState *)> s_;
};

/// One co-simulation run; frees itself; movable, not copyable.
class Run {
  public:
    Run(const std::string &scene_file, const std::string &overrides) : h_(nullptr, &otm_free) {
        OtmHandle *h = nullptr;
        check(otm_create_from_file_with(scene_file.c_str(), overrides.c_str(), &h), "otm_create_from_file_with");
        h_.reset(h);
    }
    void set(const char *name, double value) { check(otm_set_input(h_.get(), name, value), "otm_set_input"); }
    void advance(double t) { check(otm_advance(h_.get(), t), "otm_advance"); }
    double get(const char *name) const {
        double v = 0.0;
        check(otm_get_output(h_.get(), name, &v), "otm_get_output");
        return v;
    }
    double time() const {
        double t = 0.0;
        check(otm_time(h_.get(), &t), "otm_time");
        return t;
    }
    std::vector<double> field(const char *name) const {
        std::size_t n = 0;
        check(otm_field_len(h_.get(), name, &n), "otm_field_len");
        std::vector<double> v(n);
        check(otm_copy_field(h_.get(), name, v.data(), v.size()), "otm_copy_field");
        return v;
    }
    State save() const {
        OtmState *s = nullptr;
        check(otm_save_state(h_.get(), &s), "otm_save_state");
        return State(s);
    }
    void restore(const State &s) { check(otm_restore_state(h_.get(), s.get()), "otm_restore_state"); }
    void reset() { check(otm_reset(h_.get()), "otm_reset"); }

  private:
    std::unique_ptr<OtmHandle, void (*)(OtmHandle *)> h_;
};

}  // namespace otm

// The scene's law u_f (t/t_f)^2, evaluated as otm evaluates it (the same bits).
static double settlement(double t) { return 0.04 * ((t / 4.0) * (t / 4.0)); }

int main(int argc, char **argv) {
    if (argc < 2) {
        std::fprintf(stderr, "usage: %s SCENE.toml [DIVISIONS [T_END [STEPS]]]\n", argv[0]);
        return 2;
    }
    const int divisions = argc > 2 ? std::atoi(argv[2]) : 10;
    const double t_end = argc > 3 ? std::atof(argv[3]) : 4.0;
    const int steps = argc > 4 ? std::atoi(argv[4]) : 40;
    try {
        char overrides[128];
        std::snprintf(overrides, sizeof overrides, "mesh.divisions=%d\nsolver.end_time=%.17g", divisions, t_end);
        otm::Run run(argv[1], overrides);
        try {
            run.set("footing.load", 1.0);
            std::fprintf(stderr, "footing.load was accepted by a displacement-controlled footing\n");
            return 1;
        } catch (const otm::Error &e) {
            if (e.status() != OTM_ERR_UNSUPPORTED) throw;
        }
        std::printf("time,settlement,reaction,substeps\n");
        for (int k = 1; k <= steps; ++k) {
            // Communication point k: k h, the last one t_end itself (as otm run --cosim-step h).
            const double t = k == steps ? t_end : k * (t_end / steps);
            const double u = settlement(t);
            run.set("footing.settlement", u);
            run.advance(t);
            std::printf("%.17g,%.17g,%.17g,%d\n", run.time(), u, run.get("footing.reaction"),
                        static_cast<int>(run.get("solver.substeps")));
        }
        const std::vector<double> p = run.field("points.pressure");
        double pmax = 0.0;
        for (double v : p) pmax = v > pmax ? v : pmax;
        std::fprintf(stderr, "%zu material points, max pressure %.4g Pa\n", p.size(), pmax);
        run.reset();
    } catch (const std::exception &e) {
        std::fprintf(stderr, "error: %s\n", e.what());
        return 1;
    }
    return 0;
}
