"""A live plot of a tuning run: the robot's path against the reference, drawn as samples arrive.

    CDNC_URL=http://127.0.0.1:8080 python3 live_plot.py [--save run.png]

matplotlib is optional (pip install matplotlib, or apt install python3-matplotlib); without it
the example prints the tracking error as the run goes. The run is paced (realtime_factor 30:
120 s of path in 4 s; CDNC_PACE changes it) so there is something to watch; events() resumes by
itself if the connection drops.
"""
import os
import sys

from cdnc_client import Client, Done, Iteration, Sample

CONFIG = {}  # the defaults: the paper's online tuning on its 120 s path


def main():
    save = sys.argv[sys.argv.index("--save") + 1] if "--save" in sys.argv else None
    try:
        import matplotlib
        if save:
            matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        plt = None
        print("matplotlib is not installed: printing the samples instead")

    client = Client(os.environ.get("CDNC_URL", "http://127.0.0.1:8080"))
    run_id = client.start_run(CONFIG, realtime_factor=float(os.environ.get("CDNC_PACE", "30")))
    print(f"run {run_id} started")
    xs, ys, xr, yr = [], [], [], []
    if plt:
        fig, ax = plt.subplots(figsize=(6, 6))
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_aspect("equal", adjustable="datalim")
        (ref_line,) = ax.plot([], [], "--", color="grey", label="reference")
        (path_line,) = ax.plot([], [], color="C0", label="robot")
        ax.legend(loc="upper right")
        live = not save and matplotlib.get_backend().lower() != "agg"
    for event in client.events(run_id):
        if isinstance(event, Iteration):
            print(f"PSO iteration {event.iteration}: best MSE {event.best_mse}")
        elif isinstance(event, Sample):
            xs.append(event.x); ys.append(event.y); xr.append(event.x_ref); yr.append(event.y_ref)
            if not plt and len(xs) % 10 == 0:
                print(f"t = {event.t:6.1f} s  e_x = {event.e_x:+.4f} m  e_y = {event.e_y:+.4f} m")
            if plt and live and len(xs) % 5 == 0:
                path_line.set_data(xs, ys); ref_line.set_data(xr, yr)
                ax.relim(); ax.autoscale_view()
                plt.pause(0.001)
        elif isinstance(event, Done):
            print(f"run {run_id} {event.status}: MSE {event.mse}, "
                  f"RMS position {event.metrics.rms_position if event.metrics else None} m")
    if plt:
        path_line.set_data(xs, ys); ref_line.set_data(xr, yr)
        ax.relim(); ax.autoscale_view()
        ax.set_title(f"run {run_id}: {len(xs)} samples")
        if save:
            fig.savefig(save, dpi=80)
            print(f"saved {save}")
        else:
            plt.show()


if __name__ == "__main__":
    main()
