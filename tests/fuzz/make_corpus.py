"""Seeds written the way numpy and PyTorch write them (tests/fuzz/make_corpus.sh runs this with
Debian's python3-numpy and python3-torch). Usage: make_corpus.py CORPUS_DIR"""
import collections
import io
import os
import pickle
import sys
import zipfile

import numpy as np
import torch

corpus = sys.argv[1]


def out(target, name):
    os.makedirs(os.path.join(corpus, target), exist_ok=True)
    return os.path.join(corpus, target, name)


# .npy: the dtypes, byte orders and layouts numpy writes (np.save picks the header version).
arrays = {
    "f8": np.arange(6, dtype="<f8").reshape(2, 3),
    "f4_fortran": np.asfortranarray(np.arange(6, dtype="<f4").reshape(2, 3)),
    "f2": np.arange(3, dtype="<f2"),
    "be_i4": np.arange(4, dtype=">i4"),
    "u8": np.array([0, 2**63], dtype="<u8"),
    "u2": np.arange(3, dtype="<u2"),
    "bool": np.array([True, False, True]),
    "unicode_0d": np.array("female"),
    "bytes": np.array([b"ab", b"c"]),
    "scalar_f8": np.array(60.0),
    "empty": np.zeros((0, 3), dtype="<f4"),
}
for name, value in arrays.items():
    np.save(out("npy", f"numpy_{name}.npy"), value)

# .npz: an AMASS sequence's keys, stored and compressed.
amass = {
    "poses": np.zeros((2, 156)),
    "trans": np.zeros((2, 3)),
    "betas": np.zeros(16),
    "gender": np.array("male"),
    "mocap_framerate": np.array(120.0),
}
np.savez(out("npz", "numpy_amass.npz"), **amass)
np.savez_compressed(out("npz", "numpy_amass_compressed.npz"), **amass)
with zipfile.ZipFile(out("zip", "python_zipfile.zip"), "w", zipfile.ZIP_DEFLATED) as z:
    z.writestr("Accelerometer.csv", "time,seconds_elapsed,z,y,x\n1,0.0,0.1,0.2,0.3\n")
    z.writestr("folder/", "")
    z.writestr("Metadata.csv", "device name,platform\niPhone,ios\n")

# torch.save: a state dict (OrderedDict with _metadata), a Lightning-style checkpoint, and a
# processed .pt dataset (dict of lists of tensors, one sharing a storage as the original's
# IMUPoser records do).
state = collections.OrderedDict(
    [("lstm.weight_ih_l0", torch.arange(6.0).reshape(2, 3)), ("fc.bias", torch.zeros(2))])
state._metadata = collections.OrderedDict([("", {"version": 1})])
torch.save(state, out("state_dict", "torch_state_dict.pth"))
torch.save({"epoch": 3, "state_dict": state, "hyper_parameters": {"lr": 1e-3}},
           out("state_dict", "torch_lightning.ckpt"))
imu = torch.zeros(2, 5, 12)
torch.save({"acc": [imu[:, :, :3]], "ori": [imu[:, :, 3:].reshape(2, 5, 3, 3)],
            "pose": [torch.eye(3).expand(2, 24, 3, 3).clone()], "tran": [torch.zeros(2, 3)]},
           out("pt_dataset", "torch_imuposer.pt"))
torch.save({"acc": [torch.zeros(2, 6, 3)], "ori": [torch.eye(3).expand(2, 6, 3, 3).clone()],
            "pose": [torch.zeros(2, 72)], "tran": [torch.zeros(2, 3)]},
           out("pt_dataset", "torch_transpose.pt"))
for path in (out("state_dict", "torch_state_dict.pth"), out("pt_dataset", "torch_imuposer.pt")):
    with zipfile.ZipFile(path) as z:
        name = next(n for n in z.namelist() if n.endswith("data.pkl"))
        with open(out("pickle", "torch_" + os.path.basename(path) + ".pkl"), "wb") as f:
            f.write(z.read(name))
        with open(out("zip", "torch_" + os.path.basename(path)), "wb") as f:
            f.write(open(path, "rb").read())
# Plain pickles of every protocol the reader takes.
value = collections.OrderedDict([("a", [1, 2.5, "x", None, True]), ("b", (b"\x00", {"k": -7}))])
for protocol in (2, 3, 4, 5):
    with open(out("pickle", f"python_protocol{protocol}.pkl"), "wb") as f:
        pickle.dump(value, f, protocol=protocol)
