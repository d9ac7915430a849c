"""dmpkit quick start: learn a reach from one demonstration, replay it towards a new goal
and at a different speed, drive it step by step, and plot (when matplotlib is installed).

    python bindings/python/examples/quickstart.py [--save quickstart.png]
"""

import argparse

import numpy as np

import dmpkit


def demonstration():
    """1 s at 1 kHz: a minimum-jerk reach 0 -> 1 with a dip, on two DOFs."""
    t = np.linspace(0.0, 1.0, 1001)
    reach = t**3 * (10 - 15 * t + 6 * t**2) - 0.3 * np.exp(-((t - 0.5) ** 2) / (2 * 0.08**2))
    return t, np.stack([reach, 0.5 * reach], axis=1)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--save", help="write the figure to this file instead of showing it")
    args = parser.parse_args()

    T, Y = demonstration()
    dmp = dmpkit.DiscreteDMP(n_dims=2, n_basis=50)
    dmp.imitate(T, Y)
    print(dmp)

    # 1. reproduction
    _, Y_rep = dmp.open_loop()
    print(f"reproduction RMSE: {np.sqrt(np.mean((Y_rep - Y) ** 2)):.2e}")

    # 2. a new goal and a slower movement (tau = duration, s)
    dmp.configure(goal_y=[1.5, -0.5], tau=1.5)
    T_new, Y_new = dmp.open_loop()
    print(f"new goal {dmp.goal_y}, reached {Y_new[-1]} after {T_new[-1]:.2f} s")

    # 3. the same movement step by step, as a controller would run it, with a push on
    #    the second DOF between 0.3 s and 0.5 s (spatial coupling term C_t)
    dmp.reset()
    steps = []
    while dmp.t < dmp.tau - 1e-9:
        push = [0.0, 40.0] if 0.3 <= dmp.t < 0.5 else None
        y, yd, ydd = dmp.step(coupling_t=push)
        steps.append(y)
    Y_step = np.array(steps)
    print(f"stepped {len(steps)} times; final position {Y_step[-1]}")

    # 4. save and load
    again = dmpkit.DiscreteDMP.from_json(dmp.to_json())
    assert np.array_equal(again.weights, dmp.weights)

    try:
        import matplotlib

        if args.save:
            matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no plot (pip install matplotlib)")
        return

    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharex=True)
    for i, ax in enumerate(axes):
        ax.plot(T, Y[:, i], "k", lw=3, alpha=0.3, label="demonstration")
        ax.plot(T, Y_rep[:, i], "C0--", label="reproduction")
        ax.plot(T_new, Y_new[:, i], "C1", label="new goal, tau = 1.5 s")
        ax.plot(T_new[1 : len(Y_step) + 1], Y_step[:, i], "C2:", label="step() with a push")
        ax.set_title(f"DOF {i + 1}")
        ax.set_xlabel("t [s]")
    axes[0].set_ylabel("y")
    axes[0].legend()
    fig.tight_layout()
    if args.save:
        fig.savefig(args.save, dpi=100)
        print(f"figure written to {args.save}")
    else:
        plt.show()


if __name__ == "__main__":
    main()
