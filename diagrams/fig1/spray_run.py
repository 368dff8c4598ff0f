"""`SprayRun`: a finished Fig. 1 run of the spray task, what the figures read
(`diagrams.fig1.figures`, `diagrams.fig1.panels`): the one analysis of the run
(`diagrams.fig1.analysis.Fig1Analysis`), the link end-points, tool angle and normalised
joints, the `SprayLayout` read from the case's parameters, and the summary (the analysis'
numbers and the claims of Section 7.4, `diagrams.fig1.claims`). `diagrams.fig1.case.CaseStudy`
is a `SprayRun` that also writes its figures, so the figures import this module, not the one
that draws them."""

from __future__ import annotations

from functools import cached_property
from typing import Any

import numpy as np

from .analysis import Fig1Analysis
from .claims import claims
from .spray import SprayLayout, check_spray_task

__all__ = ["SprayRun"]


class SprayRun(Fig1Analysis):
    """A finished Fig. 1 run of the spray task: the analysis (one `Fig1Analysis`) and what only
    the spray task has, which the figures draw (`CaseStudy` adds writing them).

    Attributes (besides those of `Fig1Analysis`)
    ---------------------------------------------
    endpoints : ndarray (N, 3, P)
        Link end-points p_1..p_P of eqs (36)-(37) on the base ticks (the PUMA's P = 6).
    beta : ndarray (N,)
        Tool angle of eq (39).
    q_norm : ndarray (N, n)
        Normalised joints of eq (38).
    signals : dict[str, ndarray]
        The derived signals by name (``p``, ``p_star``, ``e_norm``, ``endpoints``, ``beta``,
        ``q_norm``, ``speed_ratio``, ``qd``, ``tau``, ``sigma_pca``, ``sigma_rrs``).
    summary : dict
        The JSON-able account of Section 7.4: the analysis' numbers and the claims.
    layout : SprayLayout
        The canvas, side planes, tool angle limit and joint ranges the figures draw.
    """

    @staticmethod
    def check(model: Any) -> SprayLayout:
        """Refuse, before the run, a model whose figures cannot be drawn: the task must be a
        spray task and the parameters must have the `SprayLayout` fields (a `ParameterError`
        naming what is missing)."""
        check_spray_task(model.task)
        return SprayLayout.of(model.params, model.task.n)

    @cached_property
    def layout(self) -> SprayLayout:
        return self.check(self.model)

    @cached_property
    def _spray(self) -> tuple[np.ndarray, np.ndarray]:
        task, n = self.model.task, len(self.t)
        E, B = self.along(task.endpoints, task.beta)
        P = task.endpoints.size2()
        return E.reshape(3, n, P).transpose(1, 0, 2), np.array(B).ravel()

    @cached_property
    def endpoints(self) -> np.ndarray:
        return self._spray[0]

    @cached_property
    def beta(self) -> np.ndarray:
        return self._spray[1]

    @cached_property
    def q_norm(self) -> np.ndarray:
        lay = self.layout
        return (self.q - np.asarray(lay.q_mid)) / (np.asarray(lay.dq_max) / 2)

    @cached_property
    def signals(self) -> dict[str, np.ndarray]:
        return {"p": self.p, "p_star": self.p_star, "e_norm": self.e_norm,
                "endpoints": self.endpoints, "beta": self.beta, "q_norm": self.q_norm,
                "speed_ratio": self.speed_ratio, "qd": self.qd, "tau": self.tau,
                "sigma_pca": self.sigma_pc_p, "sigma_rrs": self.sigma_rr}

    @cached_property
    def summary(self) -> dict[str, Any]:
        out = self.numbers()
        out["claims"] = claims(self, out)
        return out
