"""A building that redistributes its load, on the otm soil FMU in quasi-static mode: the
interface equation solved by Newton with the FMU's directional derivative, against a fixed-point
loop.

The footing carries its share of a building that is also supported elsewhere: the more it
settles, the more of the weight moves to the other supports. Per metre of strip footing,

    F(u) = W(t) - k_s u        (the load the structure puts on the footing)
    R(u)                       (the soil's reaction, the FMU's footing.reaction)

and every day-long communication step (H = 3600 s) must satisfy R(u) = F(u). Each interface
iteration rolls the soil back to the start of the step (fmi2SetFMUstate), imposes a settlement u
and advances one quasi-static increment:

  fixed point:  u <- u + (F(u) - R(u)) / (k_s + k_0)     (k_0 the elastic tangent of the first step)
  Newton:       u <- u + (F(u) - R(u)) / (k_s + dR/du)   (dR/du = fmi2GetDirectionalDerivative)

both to |F - R| <= 1e-6 W. The weight ramps to W over 12 hours and holds for 12.

usage: python strong_coupling.py [--fmu PATH] [--divisions 8] [--out strong_coupling.csv]
The CSV holds hour, W, u and R of the Newton solution, and the iterations of both loops.
"""

import argparse
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

P = 102831.85307179587  # Prandtl (2 + pi) c b of footing_vm [N/m]
W = 0.8 * P  # the building's weight on the footing at the end of the ramp [N/m]
K_S = 2.0e7  # how fast the structure takes load off the footing as it settles [N/m per m]
HOUR = 3600.0


def weight(hour):
    return W * min(hour / 12.0, 1.0)


def main():
    here = Path(__file__).resolve().parent
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--fmu", default=str(here.parents[1] / "target/fmu/otm_footing.fmu"))
    p.add_argument("--divisions", type=int, default=8)
    p.add_argument("--out", default="strong_coupling.csv")
    a = p.parse_args()

    md = read_model_description(a.fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    soil = FMU2Slave(
        guid=md.guid, unzipDirectory=extract(a.fmu), modelIdentifier=md.coSimulation.modelIdentifier, instanceName="soil"
    )
    soil.instantiate()
    soil.setupExperiment(startTime=0.0)
    soil.setString([vr["scene"], vr["solver.mode"]], ["footing_vm", "quasi_static"])
    soil.setInteger([vr["mesh.divisions"]], [a.divisions])
    soil.enterInitializationMode()
    soil.exitInitializationMode()

    def trial(state, t, u):
        """R(u) and dR/du after one increment from `state` at t to settlement u."""
        soil.setFMUstate(state)
        soil.setReal([vr["footing.settlement"]], [u])
        soil.doStep(currentCommunicationPoint=t, communicationStepSize=HOUR)
        r = soil.getReal([vr["footing.reaction"]])[0]
        (k,) = soil.getDirectionalDerivative([vr["footing.reaction"]], [vr["footing.settlement"]], [1.0])
        return r, k

    rows = []
    totals = {"newton": 0, "fixed_point": 0}
    u = 0.0
    k0 = None
    for step in range(24):
        t = step * HOUR
        f_of = lambda x: weight(step + 1) - K_S * x  # noqa: E731
        state = soil.getFMUstate()
        its = {}
        sol = {}
        for method in ("fixed_point", "newton"):
            x = u
            for it in range(1, 201):
                r, k = trial(state, t, x)
                if k0 is None:
                    k0 = k
                res = f_of(x) - r
                if abs(res) <= 1e-6 * W:
                    break
                x += res / (K_S + (k if method == "newton" else k0))
            else:
                raise SystemExit(f"{method} did not converge at hour {step + 1}")
            its[method] = it
            sol[method] = (x, r)
        totals["newton"] += its["newton"]
        totals["fixed_point"] += its["fixed_point"]
        # Leave the soil at the Newton solution.
        u, r = sol["newton"]
        trial(state, t, u)
        soil.freeFMUstate(state)
        rows.append((step + 1, weight(step + 1), u, r, its["newton"], its["fixed_point"], sol["fixed_point"][0]))
    soil.terminate()
    soil.freeInstance()

    with open(a.out, "w") as f:
        f.write("hour,weight,settlement,reaction,newton_iterations,fixed_point_iterations,fixed_point_settlement\n")
        for row in rows:
            f.write(",".join(repr(x) for x in row) + "\n")
    worst = max(abs(r[2] - r[6]) for r in rows)
    print(
        f"{a.out}: 24 hours; settlement {rows[-1][2] * 1e3:.4f} mm under {rows[-1][3]:.6g} N/m; interface iterations: "
        f"Newton {totals['newton']}, fixed point {totals['fixed_point']}; the two solutions differ by at most "
        f"{worst:.3e} m"
    )


if __name__ == "__main__":
    main()
