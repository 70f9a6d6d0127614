"""A plain GNU Octave / MATLAB script that rebuilds the saturated closed loop
``x' = A x + B sat(-K x)`` from exported data, simulates one initial state with ``ode15s``
and prints the indices.

The indices' integrands are extra states of the ODE (``J``, ``J_P`` net and absolute,
``J_D``), so they come out with the solver's accuracy. The run goes to ``t_final`` (by
default long enough for the energy to fall ~1e-10 of its start, from the slowest closed-loop
eigenvalue), then the exact remainder ``t_final -> inf`` of ``J``, ``J_P`` (net) and ``J_D``
of the unsaturated loop is added from Lyapunov equations when the loop provably can no longer
saturate from the state at ``t_final`` (the modal bound of
:meth:`flexdamp.simulate.ClosedLoop.command_bound`). The absolute ``J_P`` has no closed-form
remainder; like flexdamp's, it takes each motor's net remainder on its own side (one more
Lyapunov equation per motor), so that the script and flexdamp print the same quantity.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

__all__ = ["octave_script", "default_t_final", "SHADOWED_NAMES"]

#: Script names (without ``.m``) that shadow an Octave function: ``run`` (Octave warns on every run)
#: and those the script calls (it would call itself instead, and fail)
SHADOWED_NAMES = frozenset({"run", "ode15s", "odeset", "eig", "sylvester", "cond", "min", "max", "sum",
                            "abs", "sign", "sqrt", "double", "diag", "eye", "zeros", "reshape", "numel", "all",
                            "fprintf", "tic", "toc"})


def _literal(a) -> str:
    a = np.atleast_2d(np.asarray(a, dtype=float))
    def num(v: float) -> str:
        return "Inf" if v == np.inf else "-Inf" if v == -np.inf else f"{v:.17g}"
    return "[" + ";\n".join(" ".join(num(v) for v in row) for row in a) + "]"


def _cell(names) -> str:
    return "{" + ", ".join("'" + str(s).replace("'", "''") + "'" for s in names) + "}"


def default_t_final(A, B, K) -> float:
    """Seconds for the slowest closed-loop mode's energy to fall by 1e-10 (10 s to 600 s)."""
    sigma = -np.max(np.linalg.eigvals(A - B @ K).real)
    return float(np.clip(np.log(1e10) / (2 * sigma) if sigma > 0 else 600.0, 10.0, 600.0))


def octave_script(data: Mapping[str, object], initial: str | None = None, t_final: float | None = None,
                  reference: Mapping[str, float] | None = None) -> str:
    """The ``.m`` script for ``data`` (:func:`~flexdamp.plant.export.plant_arrays` with the gain,
    ``Q``, ``R``, ``V_max`` and ``x0``); simulates the initial state ``initial`` to ``t_final``
    (s). ``reference``: flexdamp's indices of the same run, printed beside Octave's."""
    missing = [k for k in ("gain", "Q", "R", "V_max", "x0") if k not in data]
    if missing:
        raise ValueError(f"format m: the script needs {', '.join(missing)} (export with a design and initial states)")
    initials = list(data["initials"])  # type: ignore[arg-type]
    initial = initials[0] if initial is None else initial
    if initial not in initials:
        raise ValueError(f"initial: must be one of {', '.join(initials)}, got {initial!r}")
    A, B, K = (np.asarray(data[k], dtype=float) for k in ("A", "B", "gain"))
    T = default_t_final(A, B, K) if t_final is None else float(t_final)
    if not T > 0:
        raise ValueError(f"t_final: must be > 0 s, got {t_final!r}")
    col = initials.index(initial) + 1
    mats = ["M", "C", "K", "F", "A", "B", "gain", "Q", "R", "S_x", "W_E", "C_y", "D_y"] + (["S"] if "S" in data else [])
    lines = [
        "% flexdamp export: rebuild and simulate the saturated closed loop x' = A x + B sat(-gain x)",
        "% in plain GNU Octave / MATLAB (no toolboxes). SI units throughout.",
        "%   q: generalized coordinates (names in `coordinates`), x = [q; dq/dt] (`states`, `state_units`),",
        "%   V: motor voltages (`motors`), M q'' + C q' + K q = F V, A/B its state space,",
        "%   i = (V - K_B .* (S_x x)) ./ R_a armature currents (A), omega = S_x x shaft speeds (rad/s),",
        "%   E = x' W_E x mechanical energy (J), y = C_y x + D_y V physical outputs (`outputs`, `output_units`),",
        "%   x0(:, k): the named initial states (`initials`).",
        "% Indices: J = 1/2 int (x'Qx + V'RV) dt, J_P = int sum V.*i dt (net and absolute), J_D = int E dt.",
        "",
    ]
    for k in mats:
        lines.append(f"{k} = {_literal(data[k])};")
    for k in ("V_max", "K_T", "K_B", "R_a"):
        lines.append(f"{k} = {_literal(np.reshape(data[k], (-1, 1)))};")
    lines.append(f"x0 = {_literal(data['x0'])};")
    for k in ("coordinates", "states", "state_units", "motors", "outputs", "output_units", "initials"):
        lines.append(f"{k} = {_cell(data[k])};")
    has_S = "S" in data
    lines += [
        "",
        f"initial = '{initial}'; x_start = x0(:, {col}); t_final = {T:.17g};",
        "n = numel(x_start);",
        "sat = @(v) min(max(v, -V_max), V_max);",
        "volts = @(x) sat(-gain * x);",
        "power = @(x) volts(x) .* ((volts(x) - K_B .* (S_x * x)) ./ R_a);",
        "rhs = @(t, z) [A * z(1:n) + B * volts(z(1:n));",
        "               0.5 * (z(1:n)' * Q * z(1:n) + volts(z(1:n))' * R * volts(z(1:n)));",
        "               sum(power(z(1:n))); sum(abs(power(z(1:n)))); z(1:n)' * W_E * z(1:n)];",
        "% its Jacobian (the saturated motors' commands do not depend on x), for ode15s",
        "unsat = @(x) double(abs(gain * x) < V_max);",
        "dV = @(x) -(unsat(x) .* gain);",
        "current = @(x) (volts(x) - K_B .* (S_x * x)) ./ R_a;",
        "dP = @(x) dV(x) .* current(x) + volts(x) .* (dV(x) - K_B .* S_x) ./ R_a;",
        "jac = @(t, z) [[A + B * dV(z(1:n)); (Q * z(1:n))' + volts(z(1:n))' * R * dV(z(1:n)); sum(dP(z(1:n)), 1);",
        "                sum(sign(power(z(1:n))) .* dP(z(1:n)), 1); 2 * z(1:n)' * W_E], zeros(n + 4, 4)];",
        "E0 = x_start' * W_E * x_start;",
        "Acl = A - B * gain;",
        "% tight tolerances. Octave's ode15s (IDA) assumes z'(0) = 0 unless given the slope, and its error",
        "% test then wants a first step of about AbsTol / |z'(0)| (a fixed 1e-6 s failed on the planar truss);",
        "% with the true slope, 1e-3 of the closed loop's fastest time scale (the motors' pole; a command",
        "% may start saturated) is a first step for a model of any size.",
        "z_start = [x_start; zeros(4, 1)];",
        "h0 = min(t_final, 1e-3 / max(abs(eig(Acl))));",
        "opts = odeset('RelTol', 1e-10, 'AbsTol', 1e-8, 'Jacobian', jac, 'InitialStep', h0, 'InitialSlope', rhs(0, z_start));",
        "tic; [t, z] = ode15s(rhs, [0 t_final], z_start, opts); wall = toc;",
        "xT = z(end, 1:n)'; idx = z(end, n+1:end)';",
        "% the exact remainder t_final -> inf of the unsaturated loop V = -gain x (Lyapunov equations)",
        "Di = diag(1 ./ R_a);",
        "Wt = {0.5 * (Q + gain' * R * gain), -gain' * Di * (-gain - diag(K_B) * S_x), W_E};",
        "tail = zeros(3, 1);",
        "% Acl' P + P Acl = -W by sylvester (Bartels-Stewart on Schur forms: core Octave and MATLAB, O(n^3);",
        "% the n^2-square Kronecker system it replaces was singular to working precision on 24 elements)",
        "for k = 1:3",
        "  W = 0.5 * (Wt{k} + Wt{k}');",
        "  P = sylvester(Acl', Acl, -W);",
        "  tail(k) = xT' * P * xT;",
        "end",
        "% each motor's net remainder, which J_P_abs takes on its side (as flexdamp does: no closed form for |p|)",
        "tail_P = zeros(numel(R_a), 1);",
        "for k = 1:numel(R_a)",
        "  W = -gain(k, :)' * (-gain(k, :) - K_B(k) * S_x(k, :)) / R_a(k); W = 0.5 * (W + W');",
        "  P = sylvester(Acl', Acl, -W);",
        "  tail_P(k) = xT' * P * xT;",
        "end",
    ]
    lines += [
        "% the unsaturated loop from xT provably never saturates if a bound on sup_t |gain_k x(t)| is",
        "% below V_max: in closed-loop modes x = sum_j v_j c_j, |gain_k x(t)| <= sum_j |gain_k v_j| |c_j|",
        "[Vm, ~] = eig(Acl); cm = Vm \\ xT;",
        "bound = abs(gain * Vm) * abs(cm);",
    ]
    if has_S:
        lines += [
            "if cond(Vm) >= 1e8  % ill-conditioned modes: the Riccati ellipsoid bound instead",
            "  bound = sqrt((xT' * S * xT) * sum((gain / S) .* gain, 2));",
            "end",
        ]
    lines.append("linear = all(bound < (1 - 1e-9) * V_max);")
    lines += [
        "if ~linear",
        "  fprintf('warning: the loop may still saturate at t_final = %g s; remainder not added\\n', t_final);",
        "  tail(:) = 0; tail_P(:) = 0;",
        "end",
        "J = idx(1) + tail(1); J_P_net = idx(2) + tail(2); J_P_abs = idx(3) + sum(abs(tail_P)); J_D = idx(4) + tail(3);",
        "% the largest armature current of any motor (A), at ode15s's steps to t_final",
        "i_all = current(z(:, 1:n)');  % every step at once (columns)",
        "peak_current = max(abs(i_all(:)));",
        "fprintf('(J_P_abs: the integral to t_final plus each motor''s net remainder on its side, as flexdamp)\\n');",
        "fprintf('initial = %s\\n', initial);",
        "fprintf('t_final = %.6g s, steps = %d, wall = %.3g s, E(t_final)/E0 = %.3g\\n', t_final, numel(t) - 1, wall, (xT' * W_E * xT) / E0);",
        "fprintf('remainder added: J %.6g, J_P_net %.6g, J_D %.6g\\n', tail(1), tail(2), tail(3));",
    ]
    ref = dict(reference or {})
    for k in ("J", "J_P_net", "J_P_abs", "J_D", "peak_current"):
        if k in ref:
            lines.append(f"fprintf('{k} = %.12g   (flexdamp: %.12g)\\n', {k}, {ref[k]!r});")
        else:
            lines.append(f"fprintf('{k} = %.12g\\n', {k});")
    lines.append("")
    return "\n".join(lines)
