"""Co-simulation of a superstructure on the otm soil FMU, with fmpy as the master.

The structure (per metre of strip footing): a mass M on a spring k (and dashpot c) standing on
the footing, a rigid footing of mass m_f on the soil. Settlements u_s, u_f positive down, the
weight ramped in over t_r (g(t) = g min(t / t_r, 1)) so that the soil is loaded slowly:

    M   u_s'' = M g(t)   - k (u_s - u_f) - c (v_s - v_f)
    m_f u_f'' = m_f g(t) + k (u_s - u_f) + c (v_s - v_f) - R

R [N/m] is the reaction of the soil (the FMU's output footing.reaction). Lockstep with explicit
exchange, every communication step of size h from t_n:
  1. the structure takes one symplectic Euler step with the reaction R_n of t_n,
  2. the new footing settlement u_f(t_n+1) is the FMU's input footing.settlement,
  3. fmi2DoStep(t_n, h): the soil reaches that settlement at t_n+1 (sub-cycled inside),
  4. R_n+1 = footing.reaction.
The explicit exchange is stable while h is well below the period of the footing mass on the
soil: with the default scene (E = 100 MPa, so about 2 pi / 140 s) h = 0.01 s diverges and
h = 0.005 s agrees with h = 0.002 s to 0.2% in R.

usage: python coupled_footing.py [--fmu PATH] [--out history.csv] [--no-plot]
                                 [--divisions 8] [--stop-time 0.6] [--step 0.005]
The CSV holds t, u_s, v_s, u_f, v_f, R with floats written so that they round-trip.
tests/tests/fmu_fmpy.rs runs this loop again with the Rust co-simulation and compares.
"""

import argparse
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

# Structure (per metre of footing), also in tests/tests/fmu_fmpy.rs
M = 1.5e4  # superstructure mass [kg/m]
K = 5.0e6  # spring [N/m per m]
C = 2.0 * 0.2 * (K * M) ** 0.5  # dashpot, 20 % of critical [N s/m per m]
M_F = 5.0e3  # footing mass [kg/m]
G = 9.81  # [m/s2]
T_R = 0.3  # weight ramp [s]


def gravity(t):
    return G * min(t / T_R, 1.0)


def structure_step(t, h, us, vs, uf, vf, r):
    """One symplectic Euler step of the structure from t with the soil reaction r held."""
    g = gravity(t)
    spring = K * (us - uf) + C * (vs - vf)
    a_s = (M * g - spring) / M
    a_f = (M_F * g + spring - r) / M_F
    vs = vs + h * a_s
    vf = vf + h * a_f
    us = us + h * vs
    uf = uf + h * vf
    return us, vs, uf, vf


def main():
    here = Path(__file__).resolve().parent
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--fmu", default=str(here.parents[1] / "target/fmu/otm_footing.fmu"))
    p.add_argument("--out", default="coupled_footing.csv")
    p.add_argument("--no-plot", action="store_true")
    p.add_argument("--divisions", type=int, default=8)
    p.add_argument("--stop-time", type=float, default=0.6)
    p.add_argument("--step", type=float, default=0.005)
    a = p.parse_args()

    md = read_model_description(a.fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    soil = FMU2Slave(
        guid=md.guid,
        unzipDirectory=extract(a.fmu),
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="soil",
    )
    soil.instantiate()
    soil.setupExperiment(startTime=0.0)
    soil.setInteger([vr["mesh.divisions"]], [a.divisions])
    soil.enterInitializationMode()
    soil.exitInitializationMode()

    h = a.step
    n = int(round(a.stop_time / h))
    us = vs = uf = vf = 0.0
    r = soil.getReal([vr["footing.reaction"]])[0]
    rows = [(0.0, us, vs, uf, vf, r)]
    for i in range(n):
        t = i * h
        us, vs, uf, vf = structure_step(t, h, us, vs, uf, vf, r)
        soil.setReal([vr["footing.settlement"]], [uf])
        soil.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        r = soil.getReal([vr["footing.reaction"]])[0]
        rows.append(((i + 1) * h, us, vs, uf, vf, r))
    soil.terminate()
    soil.freeInstance()

    with open(a.out, "w") as f:
        f.write("t,u_s,v_s,u_f,v_f,reaction\n")
        for row in rows:
            f.write(",".join(repr(x) for x in row) + "\n")
    t, u_s, v_s, u_f, v_f, rr = zip(*rows)
    print(f"{a.out}: {len(rows)} rows; final u_s = {u_s[-1]:.6g} m, u_f = {u_f[-1]:.6g} m, R = {rr[-1]:.6g} N/m "
          f"(weight {(M + M_F) * G:.6g} N/m)")

    if not a.no_plot:
        try:
            import matplotlib

            matplotlib.use("Agg")
            import matplotlib.pyplot as plt
        except ImportError:
            print("matplotlib not installed: no plot")
            return
        fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
        ax1.plot(t, [1e3 * x for x in u_s], label="superstructure u_s")
        ax1.plot(t, [1e3 * x for x in u_f], label="footing u_f (soil input)")
        ax1.set_ylabel("settlement [mm]")
        ax1.legend()
        ax2.plot(t, [1e-3 * x for x in rr], label="soil reaction R (FMU output)")
        ax2.plot(t, [1e-3 * (M + M_F) * gravity(x) for x in t], "--", label="weight (M + m_f) g(t)")
        ax2.set_xlabel("t [s]")
        ax2.set_ylabel("[kN/m]")
        ax2.legend()
        png = Path(a.out).with_suffix(".png")
        fig.savefig(png, dpi=120)
        print(f"plot: {png}")


if __name__ == "__main__":
    main()
