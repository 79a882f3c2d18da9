"""Subscribe to the live reaction of an otm run over Zenoh and plot it.

    otm run footing_vm --zenoh demo --zenoh-listen tcp/127.0.0.1:7447 &
    python examples/bridge/live_reaction.py --run demo --connect tcp/127.0.0.1:7447

Without matplotlib (or with --no-plot) it prints the samples. --out FILE writes every sample
received (JSON list) when the run's last sample arrives; --listen makes this script the listening
side (then start otm with --zenoh-connect ... --zenoh-wait 10, so that no sample is published before
this subscriber is known).
"""

import argparse
import json
import threading

import zenoh


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--run", default="demo")
    ap.add_argument("--connect", action="append", default=[])
    ap.add_argument("--listen", action="append", default=[])
    ap.add_argument("--out")
    ap.add_argument("--no-plot", action="store_true")
    ap.add_argument("--timeout", type=float, default=600.0)
    a = ap.parse_args()

    conf = zenoh.Config()
    conf.insert_json5("mode", '"peer"')
    conf.insert_json5("scouting/multicast/enabled", "false")
    conf.insert_json5("listen/endpoints", json.dumps(a.listen))
    conf.insert_json5("connect/endpoints", json.dumps(a.connect or ([] if a.listen else ["tcp/127.0.0.1:7447"])))

    samples, done = [], threading.Event()

    def on_sample(s):
        r = json.loads(s.payload.to_bytes())
        samples.append(r)
        if a.no_plot and not a.out:
            print(f"t = {r['time']:.4e} s  settlement = {r['settlement']:.4e} m  reaction = {r['reaction']:.4e} N/m")
        if r.get("last"):
            done.set()

    plot = None
    if not a.no_plot:
        try:
            import matplotlib.pyplot as plt

            plot = plt
        except ImportError:
            print("matplotlib not installed: printing instead")
            a.no_plot = True

    with zenoh.open(conf) as session:
        sub = session.declare_subscriber(f"otm/{a.run}/reaction", on_sample)
        if plot is None:
            done.wait(a.timeout)
        else:
            plot.ion()
            fig, ax = plot.subplots()
            (line,) = ax.plot([], [])
            ax.set_xlabel("settlement [m]")
            ax.set_ylabel("reaction [N/m]")
            while not done.wait(0.2):
                line.set_data([s["settlement"] for s in samples], [s["reaction"] for s in samples])
                ax.relim()
                ax.autoscale_view()
                plot.pause(0.01)
        sub.undeclare()
    if a.out:
        with open(a.out, "w") as f:
            json.dump(samples, f)
    print(f"received {len(samples)} samples")


if __name__ == "__main__":
    main()
