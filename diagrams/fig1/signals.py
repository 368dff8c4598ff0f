"""The signals of a Fig. 1 run by role: the one place their paths in the diagram are written.

`diagrams.fig1.analysis` reads a run's logs by these names, and `build_fig1_controller`
exposes the same signals as the outputs of the exported controller (`CONTROLLER_OUTPUTS`).
"""

from __future__ import annotations

__all__ = ["SIGNALS", "BOUND_REPORTS", "CONTROLLER_OUTPUTS", "ALGORITHM_OUTPUTS"]

#: The logged signals the analysis reads, by role: the one place their names are written. The
#: sub-diagrams' signals are read by the names their Figs 2-4 expose (``pca.p_star``, ...),
#: except the RRS's inner null-space basis and J† (Fig. 4 does not expose them, so that a
#: replacement such as the QP needs only its ports; they exist only in the sliding-mode RRS).
SIGNALS = {
    "lam": "lam.lam", "p_ref": "path.p_ref", "p_star": "pca.p_star", "f_pc": "pca.f_pc",
    "phi_pc": "pca.phi", "u_pc": "pca.u", "bound_pc": "pca.bound", "pd_dot": "kin.pd_dot",
    "phi_rr": "rrs.phi", "f_rr": "rrs.f_rr", "u_rr": "rrs.u", "bound_rr": "rrs.bound",
    "b": "rrs.b", "B": "rrs.nullspace.B", "jpinv": "rrs.nullspace.jpinv", "qd_d": "rrs.qd_d",
    "lam_dot": "saa.lam_dot", "f_w": "saa.f_w", "f_j": "saa.f_j", "u_w": "saa.u_w",
    "u_j": "saa.u_j", "tau": "jc.tau", "q": "robot.q", "qd": "robot.qd",
}
#: The blocks whose bound reports (`Results.summary`) the analysis reads.
BOUND_REPORTS = {"pca": "pca.law", "rrs": "rrs.law"}
#: The exposed outputs of `build_fig1_controller`: the joint torques ``tau`` first, then every
#: signal of `SIGNALS` the controller holds (all but the robot's state and the sliding-mode
#: RRS's inner null-space basis and J†, which Fig. 4 does not expose).
CONTROLLER_OUTPUTS = {"tau": SIGNALS["tau"], **{
    role: path for role, path in SIGNALS.items() if role not in ("tau", "q", "qd", "B", "jpinv")}}
#: The exposed outputs of ``build_fig1_controller(..., servo=False)``: the held joint-velocity
#: command ``qd_cmd`` sent to the joint controllers, then the same signals as
#: `CONTROLLER_OUTPUTS` (τ is the servoed robot's output then).
ALGORITHM_OUTPUTS = {"qd_cmd": "embed.y", **{
    role: path for role, path in CONTROLLER_OUTPUTS.items() if role != "tau"}}
