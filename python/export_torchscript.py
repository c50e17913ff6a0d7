#!/usr/bin/python3
"""Make a scripted TorchScript model folder from a radarplace model folder.

    /usr/bin/python3 python/export_torchscript.py SRC_MODEL_DIR DST_DIR

Reads SRC/model.json and SRC/weights.pt (written by `radarplace train`), builds the
same network in PyTorch (python/radarplace_nets.py), loads the weights strictly,
scripts it (never traces: a trace would freeze dropout) and writes DST/model.ts and
DST/model.json with runtime "torchscript". `radarplace` loads DST like any model
folder; in Python, `torch.jit.load("DST/model.ts")` gives a module with
`trunk(x)`, `head(features, stochastic)` and `forward(x)` (dropout per train()/eval()).
"""
import json
import os
import sys

import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import radarplace_nets  # noqa: E402


def main(argv):
    if len(argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    src, dst = argv[1], argv[2]
    with open(os.path.join(src, "model.json")) as f:
        manifest = json.load(f)
    if manifest.get("runtime") != "native":
        print(f"{src}/model.json: expected runtime native, got {manifest.get('runtime')!r}",
              file=sys.stderr)
        return 1
    net = radarplace_nets.build(manifest)
    state = torch.load(os.path.join(src, manifest["weights"]))
    net.load_state_dict(state, strict=True)
    net.eval()
    scripted = torch.jit.script(net)
    os.makedirs(dst, exist_ok=True)
    scripted.save(os.path.join(dst, "model.ts"))
    manifest["runtime"] = "torchscript"
    manifest["torchscript"] = "model.ts"
    manifest.pop("weights", None)
    manifest.setdefault("training", {})["exported_from"] = os.path.abspath(src)
    with open(os.path.join(dst, "model.json"), "w") as f:
        json.dump(manifest, f, indent=2)
    print(f"wrote {dst}/model.ts ({manifest['backbone']}, d={manifest['dim']})")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
