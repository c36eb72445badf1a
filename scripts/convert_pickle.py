#!/usr/bin/python3
"""Convert pickle-only source files to .npz, with only numpy installed (formats.md §8.3).

Kinds:
  smpl   SMPL model .pkl (Python 2 pickle with chumpy and scipy.sparse objects) -> SMPL-layout npz
         (v_template, shapedirs, posedirs, J_regressor dense, weights, kintree_table, f, J).
  auto   any pickle of a dict of arrays (DIP-IMU, DIP-format TotalCapture) -> npz of its numeric
         arrays, keys kept.

chumpy, scipy.sparse and other foreign classes are replaced by stand-ins that keep their state,
so neither package is needed. Nothing but allow-listed numpy reconstructors is ever executed.

usage: convert_pickle.py [--kind smpl|auto] IN.pkl OUT.npz
"""
import argparse
import os
import pickle
import sys

import numpy as np


class StandIn:
    """Replaces any class we do not know: keeps constructor args and state."""

    def __init__(self, *args, **kwargs):
        self.args = args
        self.state = {}

    def __setstate__(self, state):
        self.state = state if isinstance(state, dict) else {"state": state}

    @classmethod
    def __reduce_ex__(cls, protocol):  # pragma: no cover - never re-pickled
        raise TypeError("stand-in objects cannot be pickled")


def make_standin(module, name):
    return type(name, (StandIn,), {"__module__": module, "full_name": module + "." + name})


NUMPY_ALLOWED = {
    ("numpy.core.multiarray", "_reconstruct"),
    ("numpy.core.multiarray", "scalar"),
    ("numpy", "ndarray"),
    ("numpy", "dtype"),
    ("numpy.core.numeric", "_frombuffer"),
    ("numpy._core.multiarray", "_reconstruct"),
    ("numpy._core.multiarray", "scalar"),
    ("numpy._core.numeric", "_frombuffer"),
}
BUILTINS_ALLOWED = {("copy_reg", "_reconstructor"), ("copyreg", "_reconstructor"),
                    ("__builtin__", "object"), ("builtins", "object"),
                    ("_codecs", "encode")}  # protocol-2 pickles from Python 3 encode bytes this way


class SafeUnpickler(pickle.Unpickler):
    def find_class(self, module, name):
        if (module, name) in NUMPY_ALLOWED:
            return getattr(sys.modules[module] if module in sys.modules else __import__(module, fromlist=[name]), name)
        if (module, name) in BUILTINS_ALLOWED:
            if name == "object":
                return object
            return __import__("codecs").encode if name == "encode" else __import__("copyreg")._reconstructor
        return make_standin(module, name)


def load(path):
    with open(path, "rb") as f:
        try:
            return SafeUnpickler(f, encoding="latin1").load()
        except Exception as e:  # noqa: BLE001 - one clear line for the user
            raise SystemExit(f"error: {path}: not a readable pickle: {e}")


def to_array(value, where):
    """ndarray, chumpy stand-in (value under 'x') or scipy sparse stand-in -> dense ndarray."""
    if isinstance(value, np.ndarray):
        return value
    if isinstance(value, StandIn):
        state = value.state
        if "x" in state:  # chumpy.Ch
            return to_array(state["x"], where)
        if {"data", "indices", "indptr"} <= set(state):  # scipy.sparse CSC/CSR
            shape = state.get("_shape", state.get("shape"))
            data, indices, indptr = (np.asarray(state[k]) for k in ("data", "indices", "indptr"))
            dense = np.zeros(shape, dtype=np.float64)
            csc = "csc" in type(value).full_name
            for outer in range(len(indptr) - 1):
                for k in range(indptr[outer], indptr[outer + 1]):
                    if csc:
                        dense[indices[k], outer] = data[k]
                    else:
                        dense[outer, indices[k]] = data[k]
            return dense
    if isinstance(value, (list, tuple)) and value and all(isinstance(v, (int, float)) for v in value):
        return np.asarray(value)
    raise SystemExit(f"error: {where}: cannot convert a {type(value).__name__} to an array")


def convert_smpl(data, src):
    if not isinstance(data, dict):
        raise SystemExit(f"error: {src}: not an SMPL model (expected a dict, found {type(data).__name__})")
    required = ["v_template", "shapedirs", "J_regressor", "weights", "kintree_table", "f"]
    missing = [k for k in required if k not in data]
    if missing:
        raise SystemExit(f"error: {src}: not an SMPL model: missing {', '.join(missing)}")
    out = {}
    for key in required + ["posedirs", "J"]:
        if key in data:
            out[key] = to_array(data[key], f"{src}: {key}")
    out["v_template"] = out["v_template"].astype(np.float64)
    out["f"] = out["f"].astype(np.int64)
    out["kintree_table"] = out["kintree_table"].astype(np.int64)
    return out


def convert_auto(data, src):
    if not isinstance(data, dict):
        raise SystemExit(f"error: {src}: expected a pickled dict of arrays, found {type(data).__name__}")
    out = {}
    for key, value in data.items():
        try:
            array = to_array(value, f"{src}: {key}")
        except SystemExit:
            continue  # non-array entries (strings, nested objects) are not needed downstream
        if array.dtype.kind in "fiub":
            out[str(key)] = array
    if not out:
        raise SystemExit(f"error: {src}: no numeric arrays found")
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--kind", choices=["smpl", "auto"], default="auto")
    parser.add_argument("input")
    parser.add_argument("output")
    args = parser.parse_args()
    if not os.path.isfile(args.input):
        raise SystemExit(f"error: {args.input}: no such file")
    data = load(args.input)
    arrays = convert_smpl(data, args.input) if args.kind == "smpl" else convert_auto(data, args.input)
    tmp = args.output + ".tmp.npz"
    np.savez(tmp, **arrays)
    os.replace(tmp, args.output)
    print(f"wrote {args.output} ({len(arrays)} arrays)")


if __name__ == "__main__":
    try:
        main()
    except SystemExit as e:
        if isinstance(e.code, str):
            print(e.code, file=sys.stderr)
            sys.exit(2)
        raise
