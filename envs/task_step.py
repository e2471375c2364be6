"""The tracking task's agent step in native code: ``StepKernel`` runs
``envs/native/task_step.cc`` (compiled into the plugin library) through ctypes over all
simulations in one call.

After the physics ran one agent period, ``after_step`` advances each row's step k, its
tracking error and squared-error sum, the reward's normalized error, its termination
reason and truncation, writes the next reference block of the rows that go on into
userdata, and computes every row's observation (float64, before the float32 cast);
``observe`` computes the observations of the present state (after a reset), ``metrics``
the running metrics. The arithmetic is that of the NumPy expressions of
``TrackingTask``'s manual, operation for operation, so the doubles are the same on every
path (tests/test_env_step_paths.py computes them from the named accessors).

The kernel reads the rig through ``RigPhysics.arrays`` (qpos, qvel, plugin state,
sensordata, userdata: live (nsim, size) arrays, rows strided, entries contiguous) and the
task's own arrays, by address: ``StepKernel`` keeps every array it hands over and takes
the addresses again when one is replaced (``_bind``).
"""

from __future__ import annotations

import ctypes

import numpy as np

from roadsim.controllers.native import REFERENCE_SIZE
from roadsim.envs import _task_step_schema as schema
from roadsim.envs.physics import RigLayout
from roadsim.hydraulics.plugin import PluginLoadError, library_path

SOURCES = schema.SOURCES
"""Where a column is read (envs/native/task_step_schema.h, through the generated schema)."""
REASONS = (None,) + schema.REASONS
"""The kernel's reason codes: 0 none, then the checking order."""
_OPTIONAL = ("spring", "damper", "userdata")  # null: no specimen, no inner loop
# the task's arrays the kernel reads or writes in place, besides its reference table:
# (argument field, TrackingTask attribute, dtype)
_TASK_ARRAYS = (("bounds", "_bounds", np.float64), ("scale", "_denominators", np.float64),
                ("period", "_periods", np.float64), ("episode_steps", "_episode_steps", np.int64),
                ("k", "k", np.int64), ("last_error", "last_error", np.float64), ("sq_error", "sq_error", np.float64),
                ("reward_error", "_reward_inputs", np.float64),  # its [:, 0]: row stride 2 n_posts
                ("terminated", "_terminated", np.bool_), ("truncated", "_truncated", np.bool_))
_WINDOW, _CONSTANT = SOURCES.index("window"), SOURCES.index("constant")
_KINDS = {"i32": ctypes.c_int32, "i64": ctypes.c_int64, "ptr": ctypes.c_void_p}


class _Arguments(ctypes.Structure):
    """The kernel's argument struct, from its schema's field table."""

    _fields_ = [(name, _KINDS[kind] * count if count > 1 else _KINDS[kind])
                for name, kind, count in schema.FIELDS]


def _library():
    """The plugin library's task functions (after_step, observe, metrics), typed once per
    process, after the library's argument struct was found of ``_Arguments``'s size (a
    library of another build is refused)."""
    if _library.functions is None:
        lib = ctypes.CDLL(str(library_path()))
        try:
            size = lib.roadsim_task_step_size()
            functions = lib.roadsim_task_after_step, lib.roadsim_task_observe, lib.roadsim_task_metrics
        except AttributeError as err:
            raise PluginLoadError(f"{library_path()} has no task step ({err}): reinstall roadsim") from err
        if size != ctypes.sizeof(_Arguments):
            raise PluginLoadError(f"{library_path()}: its task step's arguments take {size} bytes, "
                                  f"envs/task_step.py's {ctypes.sizeof(_Arguments)}: reinstall roadsim")
        for f, result in zip(functions, (ctypes.c_int, None, None)):
            f.argtypes, f.restype = [ctypes.POINTER(_Arguments)], result
        _library.functions = functions
    return _library.functions


_library.functions = None


def _address(array: np.ndarray, dtype, whole: bool = False) -> int:
    """The address of ``array``'s first entry; it must be of ``dtype`` with contiguous rows
    (``whole``: C-contiguous as a whole)."""
    if array.dtype != dtype or array.strides[-1] != array.itemsize or (whole and not array.flags.c_contiguous):
        raise TypeError(f"the task step needs {np.dtype(dtype)} arrays with contiguous rows, not {array.dtype} "
                        f"with strides {array.strides}")
    return array.ctypes.data


class StepKernel:
    """The native step of ``task`` (a ``TrackingTask``) on rigs of ``layout``, whose
    observation entry j is (numerator_j - subtrahend_j) / scale: ``numerators`` and
    ``subtrahends`` name per entry a (source, column) of a row (``SOURCES``; "window": the
    column in blocks k .. k + preview side by side, "constant": 0 or 1 for 0 and g,
    "specimen_load": the post); ``x_d`` each post's window column of x_d at step k."""

    def __init__(self, layout: RigLayout, task, numerators: list, subtrahends: list, x_d: list):
        n = task.config.n_posts
        self.layout, self.task = layout, task
        columns = lambda pairs, i: np.array([SOURCES.index(p[0]) if i == 0 else p[1] for p in pairs], dtype=np.int32)
        posts = lambda values: np.asarray(values).astype(np.int32)
        self._kept = {  # every array whose address the kernel holds
            "num_source": columns(numerators, 0), "num_column": columns(numerators, 1),
            "sub_source": columns(subtrahends, 0), "sub_column": columns(subtrahends, 1),
            "x": posts(layout.qpos), "v": posts(layout.dof), "state": posts(layout.state), "x_d": posts(x_d),
            "constant": np.array([0.0, layout.gravity]), "load": np.zeros((task.nsim, n)),
            "spring": layout.spring.astype(float), "damper": layout.damper.astype(float),
            "tracking_scale": np.broadcast_to(task._tracking_scale, (n,)).astype(float),  # [m] per post
            "observation": np.empty((task.nsim, len(numerators))), "reason": np.zeros(task.nsim, dtype=np.int8),
            "current": posts(layout.current), "metrics": np.empty((task.nsim, 1 + 2 * n)),
        }
        a = self._arguments = _Arguments()
        a.nsim, a.n_posts, a.size, a.block_size = task.nsim, n, len(numerators), n * REFERENCE_SIZE
        a.state_width[:] = layout.sizes[:3]
        for name in ("num_source", "num_column", "sub_source", "sub_column", "x", "v", "state", "x_d", "current"):
            setattr(a, name, _address(self._kept[name], np.int32))
        a.source[_CONSTANT], a.stride[_CONSTANT] = _address(self._kept["constant"], np.float64), 0
        if layout.load is None:  # a specimen: its load force is computed
            a.spring, a.damper = (_address(self._kept[k], np.float64) for k in ("spring", "damper"))
        for name in ("observation", "metrics", "tracking_scale", "load"):
            setattr(a, name, _address(self._kept[name], np.float64))
        a.reason = _address(self._kept["reason"], np.int8)
        self._bound = None  # the arrays the addresses were last taken from (_bind)

    @property
    def observations(self) -> np.ndarray:
        """Every row's observation of the last call, float64 (valid until the next call)."""
        return self._kept["observation"]

    @property
    def reasons(self) -> np.ndarray:
        """Every row's ``REASONS`` code after the last ``after_step``, int8."""
        return self._kept["reason"]

    def after_step(self, physics) -> int:
        """The step (module docstring) of every row; returns how many ended."""
        return _library()[0](ctypes.byref(self._bind(physics)))

    def observe(self, physics) -> None:
        """Every row's observation of the present state into ``observations``."""
        _library()[1](ctypes.byref(self._bind(physics)))

    def metrics(self, physics) -> np.ndarray:
        """Every row's running metrics, a new (nsim, 1 + 2 n_posts) array: time [s] (k T),
        the Euclidean position error so far per post [mm] (1e3 sqrt(sum e^2 / max(k, 1)),
        Eq 5.15), the valve currents [A] (sensor)."""
        _library()[2](ctypes.byref(self._bind(physics)))
        return self._kept["metrics"].copy()

    def _bind(self, physics) -> _Arguments:
        """The arguments, with the addresses of ``physics``'s arrays and the task's, taken
        again when ``physics`` gives another array object (a backend's new models or MjData,
        the dm_env physics' new views at each call) or the task another reference table (a
        longer episode); the task changes its other arrays in place (a copied task has its
        own kernel). Every array whose address is held is kept (``_bound``), so a stale
        address cannot outlive its memory; shapes are checked before the first call."""
        a, task, arrays = self._arguments, self.task, physics.arrays
        rig = (arrays("qpos"), arrays("qvel"), arrays("plugin_state"), arrays("sensordata"), arrays("userdata"),
               task._blocks)
        if self._bound is not None and all(x is y for x, y in zip(rig, self._bound)):
            return a
        self._check_shapes(rig)
        for s, array in enumerate(rig[:4]):
            a.source[s], a.stride[s] = _address(array, np.float64), array.strides[0] // 8
        userdata, blocks = rig[4:]
        a.userdata = _address(userdata, np.float64) if task.has_inner_loop else None
        a.userdata_stride = userdata.strides[0] // 8
        a.source[_WINDOW], a.stride[_WINDOW] = _address(blocks, np.float64, whole=True), blocks.strides[0] // 8
        a.last_window = blocks.shape[1] - (task.config.preview + 1)
        tables = tuple(getattr(task, attribute) for _, attribute, _ in _TASK_ARRAYS)
        for (field, _, dtype), array in zip(_TASK_ARRAYS, tables):
            setattr(a, field, _address(array, dtype, whole=True))
        if self._bound is None:  # the first bind sets every pointer: a bug here if one is left null
            unset = [name for name, kind, _ in schema.FIELDS
                     if kind == "ptr" and not getattr(a, name) and name not in _OPTIONAL]
            if unset:
                raise RuntimeError(f"the task step's arguments {unset} have no array")
        self._bound = rig + tables
        return a

    def _check_shapes(self, rig) -> None:
        """ValueError unless the rig's arrays have a row per simulation and the layout's
        widths (userdata: room for every post's reference block) and the task's reference
        table a row per simulation and room for a preview window."""
        task, nsim, n = self.task, self.task.nsim, self.task.config.n_posts
        names = ("qpos", "qvel", "plugin_state", "sensordata", "userdata")
        widths = tuple(self.layout.sizes) + (n * REFERENCE_SIZE if task.has_inner_loop else 0,)
        for name, array, width in zip(names, rig, widths):
            enough = array.shape[1] >= width if name == "userdata" else array.shape[1] == width
            if array.ndim != 2 or array.shape[0] != nsim or not enough:
                raise ValueError(f"physics {name} of shape {array.shape}; allowed: ({nsim}, "
                                 f"{'>= ' if name == 'userdata' else ''}{width}) for this task")
        blocks = rig[5]
        if blocks.shape[0] != nsim or blocks.shape[1] < task.config.preview + 1 or blocks.shape[2] != n * REFERENCE_SIZE:
            raise ValueError(f"reference table of shape {blocks.shape}; allowed: ({nsim}, >= {task.config.preview + 1}, "
                             f"{n * REFERENCE_SIZE})")
