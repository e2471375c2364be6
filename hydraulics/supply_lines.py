"""Supply and return line interconnection, Version II (Fig 3.9), as one linear system per side.

Each side (supply, return) is: a source pressure p_src (pump, or tank) -> SECTION I
(pressure-in/pressure-out modes, Eq 3.8-3.14) -> HSM resistance R_HSM (Eq 3.1) -> HSM node
with a branch to the accumulator through a short line (its first-order R-L term, Eq 3.30)
-> SECTION II (again Eq 3.8-3.14) -> the valve port. With ``layout="close_coupled"``
SECTION II is removed and the valve sits at the HSM node (Fig 3.10). For the return side
the flow sign is reversed (positive toward the valve), which gives the same equations
(Sec. 3.2.1), so both sides share this code.

With inputs u = (p_src, p_gas, q_v) -- source pressure, accumulator gas pressure and the
flow from the line into the valve port -- the side is x' = A x + B u with outputs
y = (p_valve, q_src, q_acc) = C x + D u: the valve-port pressure, the flow drawn from the
source and the flow into the accumulator. The accumulator's gas (Eq 3.34) is the only
nonlinear part and is integrated outside this system.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from roadsim.hydraulics.accumulator import Accumulator
from roadsim.hydraulics.line_modes import FlowOutputModes, PressureOutputModes, StateSpace
from roadsim.hydraulics.transmission_line import LineSection

LAYOUTS = ("none", "close_coupled", "full")


@dataclass(frozen=True)
class LineSide:
    """One side of the hydraulic supply (SI). ``section_2`` is unused when close-coupled."""

    section_1: LineSection  # HPS <-> HSM hose
    section_2: LineSection  # HSM <-> valve hose
    accumulator_line: LineSection  # short connection line HSM node <-> accumulator
    accumulator: Accumulator
    hsm_resistance: float  # R_HSM [Pa s/m^3], Eq 3.1
    source_pressure: float  # pump (supply) or tank (return) pressure [Pa]


@dataclass(frozen=True)
class HydraulicSupply:
    """Both sides plus the model options: layout, modes per section, frequency correction."""

    supply: LineSide
    return_: LineSide
    layout: str = "full"
    modes: int = 6
    correction: str = "dissipative"

    def __post_init__(self):
        if self.layout not in LAYOUTS[1:]:
            raise ValueError(f"layout = {self.layout!r}; allowed: close_coupled, full")


class LineSideModel:
    """The linear system of one side; ``system`` is a ``StateSpace`` (see module docstring)."""

    def __init__(self, side: LineSide, layout: str, modes: int, correction: str):
        self.side, self.layout = side, layout
        self.section_1 = PressureOutputModes(side.section_1, modes, correction).system
        self.section_2 = PressureOutputModes(side.section_2, modes, correction).system if layout == "full" else None
        self.branch = FlowOutputModes(side.accumulator_line, 0).system
        self.system = self._assemble()

    def _assemble(self) -> StateSpace:
        s1, s2, br = self.section_1, self.section_2, self.branch
        n1, na = s1.a.shape[0], br.a.shape[0]
        n2 = 0 if s2 is None else s2.a.shape[0]
        n = n1 + n2 + na
        i1, i2, ia = slice(0, n1), slice(n1, n1 + n2), slice(n1 + n2, n)
        r = self.side.hsm_resistance

        def row(n_cols):
            return np.zeros((1, n_cols))

        # node flow from section I: q_d1 = q_branch,u + (q_u2 | q_v)  -> q_d1 = Eq x + Fq u
        e_q, f_q = row(n), row(3)
        e_q[0, ia] = br.c[0]
        if s2 is not None:
            e_q[0, i2] = s2.c[1]
        else:
            f_q[0, 2] = 1.0
        # HSM node pressure: p_H = p_d1 - R_HSM q_d1  -> p_H = Ep x + Fp u
        e_p = -r * e_q
        e_p[0, i1] += s1.c[0]
        f_p = -r * f_q

        a, b = np.zeros((n, n)), np.zeros((n, 3))
        # section I: inputs (p_src, q_d1)
        a[i1, i1] += s1.a
        b[i1, 0] += s1.b[:, 0]
        a[i1] += np.outer(s1.b[:, 1], e_q)
        b[i1] += np.outer(s1.b[:, 1], f_q)
        # accumulator branch: inputs (p_H, p_gas)
        a[ia, ia] += br.a
        a[ia] += np.outer(br.b[:, 0], e_p)
        b[ia] += np.outer(br.b[:, 0], f_p)
        b[ia, 1] += br.b[:, 1]
        # section II: inputs (p_H, q_v)
        if s2 is not None:
            a[i2, i2] += s2.a
            a[i2] += np.outer(s2.b[:, 0], e_p)
            b[i2] += np.outer(s2.b[:, 0], f_p)
            b[i2, 2] += s2.b[:, 1]

        c, d = np.zeros((3, n)), np.zeros((3, 3))
        if s2 is not None:
            c[0, i2] = s2.c[0]  # valve pressure = p_d2
        else:
            c[0], d[0] = e_p[0], f_p[0]  # valve at the HSM node
        c[1, i1] = s1.c[1]  # q_u1, drawn from the source
        c[2, ia] = br.c[1]  # q_branch,d, into the accumulator
        return StateSpace(a=a, b=b, c=c, d=d)

    def stored_volume(self, x: np.ndarray, u: np.ndarray) -> float:
        """Oil stored in the hoses by compression beyond the rest state [m^3]:
        sum over sections of (A l / beta_e) ((p_u + p_d)/2 - p_src), exact for the linear
        pressure profile of steady flow and at rest (the branch is incompressible, Eq 3.30)."""
        s1, s2 = self.section_1, self.section_2
        n1 = s1.a.shape[0]
        p_src = self.side.source_pressure
        p_d1 = float(s1.c[0] @ x[:n1])
        sections = [(self.side.section_1, u[0], p_d1)]
        if s2 is not None:
            n2 = s2.a.shape[0]
            q_u2 = float(s2.c[1] @ x[n1:n1 + n2])
            q_d1 = float(x[n1 + n2]) + q_u2  # branch upstream flow + section II draw
            p_h = p_d1 - self.side.hsm_resistance * q_d1
            sections.append((self.side.section_2, p_h, float(s2.c[0] @ x[n1:n1 + n2])))
        return sum(sec.capacitance * (0.5 * (pu + pd) - p_src) for sec, pu, pd in sections)

    def modal_basis(self) -> np.ndarray:
        """T with x = T z, z the plugin's modal line states (``hydraulics/plugin/modal_form.h``):
        for each complex pole pair by rising Im lambda the columns (Re v, Im v), then each real
        pole's v by rising lambda; every eigenvector v scaled to 1 at its largest entry."""
        lam, vectors = np.linalg.eig(self.system.a)
        tol = 1e-9 * np.abs(lam)
        pairs = [i for i in np.argsort(lam.imag) if lam[i].imag > tol[i]]
        reals = [i for i in np.argsort(lam.real) if abs(lam[i].imag) <= tol[i]]
        columns = []
        for i in pairs + reals:
            v = vectors[:, i] / vectors[np.argmax(np.abs(vectors[:, i])), i]
            columns += [v.real, v.imag] if i in pairs else [v.real]
        return np.column_stack(columns)

    def rest_state(self) -> np.ndarray:
        """Modal states at rest with no flow: every pressure equals the source pressure."""
        p = self.side.source_pressure
        return self.system.steady_state(np.array([p, p, 0.0]))
