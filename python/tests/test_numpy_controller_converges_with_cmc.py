"""A controller written here in numpy — VS through the (damped) pseudo-inverse of J_s, projected
into the null space of A(q) — converges below 2 px with ‖A q̇‖ < 1e-8, and its report compares
its commands with the ground truth. It is the README's ten-line controller."""

import numpy as np

import floatsim


def vs_in_cmc_null_space(sim, obs, f):
    q, nv = obs.commanded_qpos, sim.model.nv
    held = (q[7:] < sim.model.joint_lower + 0.05) | (q[7:] > sim.model.joint_upper - 0.05)
    C = np.vstack([sim.model.cmm(q), np.eye(nv)[6:][held]])  # A(q) q̇ = 0, held joints still
    N = np.eye(nv) - np.linalg.pinv(C) @ C
    J = sim.model.feature_jacobian(q, obs.features, obs.feature_depths) @ N / f
    e = (obs.features - obs.desired_features).ravel() / f
    qdot = N @ J.T @ np.linalg.solve(J @ J.T + 1e-2 * np.eye(8), -1.0 * e)
    return qdot * min(1, 0.8 / np.abs(qdot[6:]).max())  # within the joint speed limit


def test_numpy_vs_in_the_null_space_of_a_converges_and_keeps_the_momentum(tmp_path):
    sim = floatsim.Simulation(duration=8, control_rate=100, images=True)
    obs, f = sim.reset(), sim.model.camera["fx"]
    worst = 0.0
    while not sim.done:
        assert obs.features is not None, obs.t
        qdot = vs_in_cmc_null_space(sim, obs, f)
        worst = max(worst, np.linalg.norm(sim.model.cmm(obs.commanded_qpos) @ qdot))
        obs = sim.step(qdot)
    assert obs.visual_error < 2.0, obs.visual_error
    assert worst < 1e-8, worst
    r = sim.finish(out=tmp_path / "numpy")
    s = r.summary
    assert s["stack"] == "Python controller"
    assert s["final_visual_error_px"] < 2.0 and s["converged_at_s"] is not None
    # What floatsim measured of the commands agrees: ‖A q̇‖ on its own model, every tick.
    assert s["max_commanded_momentum"] < 1e-8
    assert s["control_ticks"] == 800  # 8 s at 100 Hz
    # The report compares the commanded base with MuJoCo's, from the same columns as the CLI's.
    ts = r.timeseries
    for c in ["commanded_base_yaw_deg", "measured_base_yaw_deg", "base_orientation_error_deg"]:
        assert np.isfinite(ts[c]).all(), c
    assert abs(ts["commanded_base_yaw_deg"].iloc[-1]) > 1.0  # the base turned, by CMC alone
    html = (tmp_path / "numpy" / "report.html").read_text()
    assert "Python controller" in html and "commanded" in html
    assert (tmp_path / "numpy" / "camera_end.png").is_file()
