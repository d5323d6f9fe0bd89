"""Independent model of spec/PLANT.md's engine `model`: the real plant that the
controllers do not know (sensing latency and noise, actuator latency and lag, a
mismatched robot, the plant's own RK4 substeps).

Plain Python 3 standard library.  Written from PLANT.md, MODEL.md and
BASELINES.md, not from the C++ sources.  It reuses reference_model.py's
reference path, laws, dynamic inversion and scorecard (MODEL.md's parts, which
that module already checks) and writes PLANT.md's sample loop anew:

    result = run(config_dict, weights=None, torques=None, measured=None)

Noise is drawn by the product's own generator, which this model does not
reproduce: when a sensing sigma is non-zero, pass the product's measured
columns as `measured` ({"x_meas": [...], ...}) and the controller sees those
(PLANT.md: "that check feeds in the measured columns the result reports").
With every sigma zero the model computes m(k) itself, and the measured columns
it returns can be compared with the product's.
"""

import math

import reference_model as rm

PLANT_DEFAULTS = {
    "engine": "model",
    "robot": {"mass": None, "inertia": None, "wheel_radius": None, "track_width": None},
    "substeps": None,
    "sensing": {"latency": 0.0, "position_noise": 0.0, "heading_noise": 0.0,
                "velocity_noise": 0.0, "seed": 1},
    "actuator": {"latency": 0.0, "time_constant": 0.0},
}

MEASURED = ["x_meas", "y_meas", "theta_meas", "v_meas", "omega_meas"]
APPLIED = ["tau_right_applied", "tau_left_applied"]


def grid_steps(value, step):
    """n with n*step == value (PLANT.md: a latency is a multiple of the plant's step)."""
    n = rm.round_half_away(value / step)
    assert abs(n * step - value) <= 1e-9 * max(value, step), (value, step)
    return n


def real_robot(cfg):
    robot = dict(cfg["robot"])
    for key, value in cfg["plant"]["robot"].items():
        if value is not None:
            robot[key] = value
    return robot


def derivative(robot, cfg, t, s, tau):
    """MODEL.md eqs. 2 and 7 with the disturbance d(t) on v and omega."""
    x, y, th, v, w = s
    d = float(cfg["disturbance"]["amplitude"]) * math.sin(float(cfg["disturbance"]["frequency"]) * t)
    r, L = float(robot["wheel_radius"]), float(robot["track_width"])
    m, inertia = float(robot["mass"]), float(robot["inertia"])
    return ((v + d) * math.cos(th), (v + d) * math.sin(th), w + d,
            (tau[0] + tau[1]) / (m * r), L * (tau[0] - tau[1]) / (2.0 * r * inertia))


def clamp(robot, s):
    x, y, th, v, w = s
    r, L, wmax = float(robot["wheel_radius"]), float(robot["track_width"]), float(robot["max_wheel_speed"])
    wr = min(max((v + w * L / 2.0) / r, -wmax), wmax)
    wl = min(max((v - w * L / 2.0) / r, -wmax), wmax)
    return (x, y, th, r * (wr + wl) / 2.0, r * (wr - wl) / L)


def rk4(robot, cfg, s, t, h, q_start, q_mid, q_end):
    """One plant step: each RK4 stage reads the applied torque at its own time."""
    k1 = derivative(robot, cfg, t, s, q_start)
    k2 = derivative(robot, cfg, t + h / 2, tuple(a + h / 2 * b for a, b in zip(s, k1)), q_mid)
    k3 = derivative(robot, cfg, t + h / 2, tuple(a + h / 2 * b for a, b in zip(s, k2)), q_mid)
    k4 = derivative(robot, cfg, t + h, tuple(a + h * b for a, b in zip(s, k3)), q_end)
    s = tuple(a + h / 6.0 * (b1 + 2 * b2 + 2 * b3 + b4) for a, b1, b2, b3, b4 in zip(s, k1, k2, k3, k4))
    return clamp(robot, s)


def law(kind, gains, memory, seen, ref_k, nominal):
    """The torques asked for at k from the measured state `seen` (BASELINES.md, MODEL.md)."""
    x, y, th, v, w = seen
    dx, dy = ref_k["x"] - x, ref_k["y"] - y
    c, sn = math.cos(th), math.sin(th)
    ex, ey, eth = dx * c + dy * sn, dy * c - dx * sn, rm.wrap(ref_k["theta"] - th)
    if kind == "cdnc":
        (v11, v12, v13, v24, v25, v26, v37, v38, v39, w11, w12, w13, w21, w22, w23, M1, M2) = gains
        ex_p, ey_p, eth_p, tr_p, tl_p = memory
        nx = ex * v11 + (ex + ex_p) * v12 + (ex - ex_p) * v13
        ny = ey * v24 + (ey + ey_p) * v25 + (ey - ey_p) * v26
        nt = eth * v37 + (eth + eth_p) * v38 + (eth - eth_p) * v39
        ox, oy, ot = math.tanh(nx / 2.0), math.tanh(ny / 2.0), math.tanh(nt / 2.0)
        return (ox * w11 + oy * w12 + ot * w13 + M1 * tr_p,
                ox * w21 + oy * w22 + ot * w23 + M2 * tl_p), (ex, ey, eth)
    rule = rm.kanayama if kind == "kanayama" else rm.ramsete
    vc, wc = rule(gains, ex, ey, eth, ref_k["v"], ref_k["omega"])
    return rm.dynamic_inversion(nominal, vc, wc, v, w, gains[-2], gains[-1]), (ex, ey, eth)


def run(config_dict=None, weights=None, torques=None, measured=None):
    """{"samples", "mse", "metrics", "outcome"} of PLANT.md's sample loop."""
    given = dict(config_dict or {})
    plant = rm.deep_merge(PLANT_DEFAULTS, given.pop("plant", {}))
    cfg = rm.deep_merge(rm.DEFAULTS, given)
    cfg["plant"] = plant
    assert plant["engine"] == "model"
    kind = cfg["controller"]["kind"]
    if weights is None and torques is None:
        weights = rm.DEFAULT_GAINS[kind]
    ts = float(cfg["sample_time"])
    if cfg["trajectory"]["kind"] == "waypoints" and "duration" not in given.get("trajectory", {}):
        import waypoints_model
        cfg["trajectory"]["duration"] = waypoints_model.knots(given["trajectory"])[-1]
    n = rm.round_half_away(float(cfg["trajectory"]["duration"]) / ts)
    n_run = len(torques) if torques is not None else n
    nominal, real = cfg["robot"], real_robot(cfg)
    ref = rm.reference(cfg, n)                       # what the controllers track
    real_cfg = dict(cfg, robot=real)
    ref_real = rm.reference(real_cfg, n)             # its wheel speeds for the real wheels
    steps = int(plant["substeps"] if plant["substeps"] is not None else cfg["substeps"])
    h = ts / steps
    sensing, actuator = plant["sensing"], plant["actuator"]
    n_sense = grid_steps(float(sensing["latency"]), h) if sensing["latency"] else 0
    n_act = grid_steps(float(actuator["latency"]), h) if actuator["latency"] else 0
    T = float(actuator["time_constant"])
    noisy = any(float(sensing[key]) > 0 for key in ("position_noise", "heading_noise", "velocity_noise"))
    lim = float(cfg["controller"]["torque_limit"])
    ip = cfg["initial_pose"]
    states = [(float(ip["x"]), float(ip["y"]), float(ip["theta"]), 0.0, 0.0)]  # at every step boundary
    commands, q = [], (0.0, 0.0)
    memory = (0.0, 0.0, 0.0, 0.0, 0.0)
    gains = [float(w) for w in weights] if weights is not None else None
    columns = rm.COLUMNS + MEASURED + APPLIED
    cols = dict((c, []) for c in columns)
    requested, total, outcome = [], 0.0, "completed"

    def command_at(step):
        """u(t) = tau(j) for the largest j with t_j + latency <= t; zero before."""
        return commands[(step - n_act) // steps] if step >= n_act else (0.0, 0.0)

    for k in range(n_run):
        s = states[k * steps]
        if not all(math.isfinite(v) for v in s):
            outcome = "diverged"
            break
        x, y, th, v, w = s
        rf = ref[k]
        dx, dy = rf["x"] - x, rf["y"] - y
        c, sn = math.cos(th), math.sin(th)
        ex, ey, eth = dx * c + dy * sn, dy * c - dx * sn, rm.wrap(rf["theta"] - th)
        r, L = float(real["wheel_radius"]), float(real["track_width"])
        wR, wL = (v + w * L / 2.0) / r, (v - w * L / 2.0) / r
        cost = ex * ex + ey * ey + eth * eth + (ref_real[k]["wrr"] - wR) ** 2 + (ref_real[k]["wrl"] - wL) ** 2
        seen = states[max(0, k * steps - n_sense)]
        if noisy:
            seen = tuple(float(measured[name][k]) for name in MEASURED)
        if torques is not None:
            asked = (float(torques[k][0]), float(torques[k][1]))
        else:
            asked, seen_error = law(kind, gains, memory, seen, rf, nominal)
        requested.append(asked)
        tau = (min(max(asked[0], -lim), lim), min(max(asked[1], -lim), lim))
        if torques is None:
            memory = seen_error + tau
        commands.append(tau)
        applied = q if T > 0 else command_at(k * steps)
        row = {"t": k * ts, "x": x, "y": y, "theta": th, "v": v, "omega": w,
               "wheel_right": wR, "wheel_left": wL, "tau_right": tau[0], "tau_left": tau[1],
               "x_ref": rf["x"], "y_ref": rf["y"], "theta_ref": rf["theta"],
               "e_x": ex, "e_y": ey, "e_theta": eth, "cost": cost,
               "tau_right_applied": applied[0], "tau_left_applied": applied[1]}
        row.update(zip(MEASURED, seen))
        for name in columns:
            cols[name].append(row[name])
        total += cost
        if k + 1 == n_run:
            break
        for j in range(steps):
            g = k * steps + j
            u = command_at(g)
            if T > 0:  # q' = (u - q)/T taken exactly within the step
                q_mid = tuple(a + (b - a) * math.exp(-h / (2 * T)) for a, b in zip(u, q))
                q_end = tuple(a + (b - a) * math.exp(-h / T) for a, b in zip(u, q))
                stages, q = (q, q_mid, q_end), q_end
            else:
                stages = (u, u, u)
            states.append(rk4(real, cfg, states[-1], k * ts + j * h, h, *stages))
    m = len(cols["t"])
    return {"samples": cols, "mse": total / m if m else float("nan"),
            "metrics": rm.scorecard(cfg, cols, requested), "outcome": outcome,
            "states": states, "steps": steps, "sensing_steps": n_sense}
