"""SensorimotorRecorder: builds the paper's matrices S_m (Eq. 2-5) and A (Eq. 6) online."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_mmimit.errors import ConfigError
from drake_mmimit.exploration.dataset import SensorimotorDataset
from drake_mmimit.exploration.primitives import ActuationPrimitives


class SensorimotorRecorder(LeafSystem):
    """Samples every modality at t0_i and t0_i + d/2 and records the differences.

    Column i of each S_m is s_m(t0_i + d/2) - s_m(t0_i) (Eq. 2-4) and column i of A is the
    command v_i in force over that half (Eq. 6). The return stroke is recorded too, as a
    second sample: s_m(t0_i + d) - s_m(t0_i + d/2) with -v_i (an improvement the design
    invites; the paper's variant uses the first half only). Where each stroke started,
    s_m(t0_i) and s_m(t0_i + d/2), is kept beside it (issue "The learned press": the posture a
    column was babbled at). A column is valid when every ``<name>_valid`` input (for the
    modalities listed in ``validity``) was 1 at both ends.

    .. pydrake_system::

        name: SensorimotorRecorder
        input_ports:
        - <modality> (one per modality, in order)
        - velocity
        - <modality>_valid (for the modalities in ``validity``)

    The sensed modalities are sampled at the half-stroke boundaries; the command is latched
    in the middle of each half (t0_i + d/4: +v_i, t0_i + 3d/4: -v_i), so that column i of A
    is the command of primitive i whatever order events at one instant run in.
    """

    def __init__(
        self,
        modalities: Mapping[str, int],
        num_joints: int,
        primitives: ActuationPrimitives,
        validity: Sequence[str] = (),
    ):
        super().__init__()
        if not modalities:
            raise ConfigError("modalities: expected at least one modality")
        for name, size in modalities.items():
            if int(size) < 1:
                raise ConfigError(f"modalities[{name!r}]: expected size >= 1, got {size}")
        unknown = [v for v in validity if v not in modalities]
        if unknown:
            raise ConfigError(f"validity: {unknown} are not modalities {list(modalities)}")
        if num_joints != primitives.J:
            raise ConfigError(f"num_joints: expected {primitives.J} (the primitives' J), got {num_joints}")
        self.modality_names = tuple(modalities)
        self.modality_sizes = tuple(int(modalities[n]) for n in self.modality_names)
        self._rows = np.cumsum((0, *self.modality_sizes))
        M, J, N = int(self._rows[-1]), int(num_joints), primitives.N
        self._M, self._J, self._N = M, J, N
        self._p = primitives
        self._inputs = [
            self.DeclareVectorInputPort(n, s) for n, s in zip(self.modality_names, self.modality_sizes, strict=True)
        ]
        self._command = self.DeclareVectorInputPort("velocity", J)
        self._valid_inputs = [self.DeclareVectorInputPort(f"{v}_valid", 1) for v in validity]
        # Layout of the one state vector.
        sizes = dict(
            v_latched=J,
            s_prev=M,
            ok_prev=1,
            S=M * N,
            A=J * N,
            S_ret=M * N,
            A_ret=J * N,
            ok=N,
            ok_ret=N,
            count=2,
            S0=M * N,
            S0_ret=M * N,
        )
        self._slices = {}
        offset = 0
        for key, size in sizes.items():
            self._slices[key] = slice(offset, offset + size)
            offset += size
        self._state = self.DeclareDiscreteState(offset)
        self._s = np.zeros(M)
        half = primitives.duration / 2
        self.DeclarePeriodicDiscreteUpdateEvent(half, primitives.start, self._update)
        # The command is latched in the middle of each half-stroke, not read at its ends,
        # where the source switches at the same instant (which of two events at one time
        # acts first must not matter).
        self.DeclarePeriodicDiscreteUpdateEvent(half, primitives.start + half / 2, self._latch)

    def _latch(self, context, discrete_state) -> None:
        x = discrete_state.get_mutable_vector(self._state).get_mutable_value()
        x[self._slices["v_latched"]] = self._command.Eval(context)

    def _sample(self, context) -> tuple[np.ndarray, bool]:
        for port, a, b in zip(self._inputs, self._rows[:-1], self._rows[1:], strict=True):
            self._s[a:b] = port.Eval(context)
        ok = all(p.Eval(context)[0] > 0.5 for p in self._valid_inputs)
        return self._s, ok

    def _update(self, context, discrete_state) -> None:
        k = int(round((context.get_time() - self._p.start) / (self._p.duration / 2)))
        if k < 0 or k > 2 * self._N:
            return
        x = discrete_state.get_mutable_vector(self._state).get_mutable_value()
        sl = self._slices
        s, ok = self._sample(context)
        ok_both = float(ok and x[sl["ok_prev"]][0] > 0.5)
        M, J, N = self._M, self._J, self._N
        if k % 2 == 1:  # the middle of primitive i: the paper's sample
            i = k // 2
            x[sl["S"]].reshape(M, N)[:, i] = s - x[sl["s_prev"]]
            x[sl["S0"]].reshape(M, N)[:, i] = x[sl["s_prev"]]
            x[sl["A"]].reshape(J, N)[:, i] = x[sl["v_latched"]]
            x[sl["ok"]][i] = ok_both
            x[sl["count"]][0] = i + 1
        elif k >= 2:  # the end of primitive i: the return stroke
            i = k // 2 - 1
            x[sl["S_ret"]].reshape(M, N)[:, i] = s - x[sl["s_prev"]]
            x[sl["S0_ret"]].reshape(M, N)[:, i] = x[sl["s_prev"]]
            x[sl["A_ret"]].reshape(J, N)[:, i] = x[sl["v_latched"]]
            x[sl["ok_ret"]][i] = ok_both
            x[sl["count"]][1] = i + 1
        x[sl["s_prev"]] = s
        x[sl["ok_prev"]] = float(ok)

    def recorded(self, context) -> dict:
        """The matrices recorded so far: S blocks (name -> rows x n), A, their return-stroke
        counterparts, where each stroke started (``start_blocks``, ``return_start_blocks``)
        and the validity of each column (n = primitives finished)."""
        x = context.get_discrete_state(self._state).value()
        sl = self._slices
        M, J, N = self._M, self._J, self._N
        n, n_ret = (int(c) for c in x[sl["count"]])
        S = x[sl["S"]].reshape(M, N)[:, :n]
        S_ret = x[sl["S_ret"]].reshape(M, N)[:, :n_ret]
        S0, S0_ret = x[sl["S0"]].reshape(M, N)[:, :n], x[sl["S0_ret"]].reshape(M, N)[:, :n_ret]
        blocks, blocks_ret, starts, starts_ret = {}, {}, {}, {}
        for name, a, b in zip(self.modality_names, self._rows[:-1], self._rows[1:], strict=True):
            blocks[name] = S[a:b].copy()
            blocks_ret[name] = S_ret[a:b].copy()
            starts[name] = S0[a:b].copy()
            starts_ret[name] = S0_ret[a:b].copy()
        return {
            "blocks": blocks,
            "A": x[sl["A"]].reshape(J, N)[:, :n].copy(),
            "valid": x[sl["ok"]][:n] > 0.5,
            "return_blocks": blocks_ret,
            "A_return": x[sl["A_ret"]].reshape(J, N)[:, :n_ret].copy(),
            "return_valid": x[sl["ok_ret"]][:n_ret] > 0.5,
            "start_blocks": starts,
            "return_start_blocks": starts_ret,
        }

    def dataset(
        self,
        context,
        *,
        joint_names: Sequence[str],
        joint_lower: Sequence[float],
        joint_upper: Sequence[float],
        normalisation: Mapping[str, dict] | None = None,
        provenance: dict | None = None,
    ) -> SensorimotorDataset:
        """What was recorded so far as a :class:`SensorimotorDataset` (``context``: the root
        context of the diagram this recorder is in); ``normalisation`` holds each
        modality's, as data (see :func:`drake_mmimit.senses.ModalityNormalisation`)."""
        rec = self.recorded(self.GetMyContextFromRoot(context))
        normalisation = dict(normalisation or {})
        return SensorimotorDataset(
            blocks=rec["blocks"],
            A=rec["A"],
            joint_names=list(joint_names),
            joint_lower=np.asarray(joint_lower, float),
            joint_upper=np.asarray(joint_upper, float),
            duration=self._p.duration,
            normalisation={k: dict(normalisation.get(k, {})) for k in rec["blocks"]},
            valid=rec["valid"],
            return_blocks=rec["return_blocks"],
            A_return=rec["A_return"],
            return_valid=rec["return_valid"],
            start_blocks=rec["start_blocks"],
            return_start_blocks=rec["return_start_blocks"],
            provenance=[dict(provenance or {})],
        )
