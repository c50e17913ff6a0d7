#!/usr/bin/python3
"""Compare a C++ network dump against torchvision's architectures.

    /usr/bin/python3 python/check_architecture.py DUMP.txt

DUMP.txt (written by bench/model/architecture_check) has lines
`<backbone> <name> <dim0>x<dim1>...` for every parameter and buffer, and
`<backbone> @trunk_output <shape>` for the trunk's output at W=256. Each backbone is
compared with torchvision.models.<backbone>(weights=None) whose first convolution takes
1 channel: every trunk tensor must exist with the same name and shape and vice versa;
the head (classifier.0 / classifier.3) must match VGG's fc6/fc7 shapes for d=4096.
Exit status 0 iff everything matches.
"""
import sys
from collections import defaultdict

import torch
import torchvision


def torchvision_reference(backbone):
    if backbone == "vgg19":
        m = torchvision.models.vgg19(weights=None)
        m.features[0] = torch.nn.Conv2d(1, 64, 3, padding=1)
        trunk = lambda x: torch.flatten(m.avgpool(m.features(x)), 1)
        skip = ("classifier.6.",)  # the 1000-class layer is not part of the embedding
    else:
        m = getattr(torchvision.models, backbone)(weights=None)
        m.conv1 = torch.nn.Conv2d(1, 64, 7, 2, 3, bias=False)

        def trunk(x):
            x = m.maxpool(m.relu(m.bn1(m.conv1(x))))
            x = m.layer4(m.layer3(m.layer2(m.layer1(x))))
            return torch.flatten(m.avgpool(x), 1)
        skip = ("fc.",)
    m.eval()
    tensors = {n: tuple(t.shape) for n, t in list(m.named_parameters()) + list(m.named_buffers())
               if not n.startswith(skip)}
    with torch.no_grad():
        out = tuple(trunk(torch.zeros(1, 1, 256, 256)).shape)
    return tensors, out


def main(path):
    ours = defaultdict(dict)
    outputs = {}
    for line in open(path):
        backbone, name, shape = line.split()
        dims = tuple(int(d) for d in shape.split("x")) if shape != "scalar" else ()
        if name == "@trunk_output":
            outputs[backbone] = dims
        else:
            ours[backbone][name] = dims
    ok = True
    for backbone, tensors in ours.items():
        ref, ref_out = torchvision_reference(backbone)
        trunk = {n: s for n, s in tensors.items() if not n.startswith("classifier.")}
        head = {n: s for n, s in tensors.items() if n.startswith("classifier.")}
        missing = sorted(set(ref) - set(trunk))
        extra = sorted(set(trunk) - set(ref) - {n for n in ref if n.startswith("classifier.")})
        shape_diff = [n for n in trunk if n in ref and ref[n] != trunk[n]]
        # torchvision VGG's classifier.0/.3 are part of `ref`; compare them to our head.
        for n in [n for n in ref if n.startswith("classifier.")]:
            if head.get(n) != ref[n]:
                shape_diff.append(n)
            missing = [m for m in missing if m != n]
        count = lambda d: sum(int(torch.tensor(s).prod()) if s else 1 for s in d.values())
        trunk_params_ref = sum(int(torch.tensor(s).prod()) for n, s in ref.items()
                               if not n.startswith("classifier.") and "running" not in n
                               and "num_batches" not in n)
        trunk_params_ours = sum(int(torch.tensor(s).prod()) for n, s in trunk.items()
                                if "running" not in n and "num_batches" not in n)
        same = not missing and not extra and not shape_diff and outputs.get(backbone) == ref_out
        ok &= same
        print(f"{backbone}: {'MATCH' if same else 'MISMATCH'}  trunk tensors {len(trunk)} "
              f"(torchvision {len([n for n in ref if not n.startswith('classifier.')])}), "
              f"trunk parameters {trunk_params_ours:,} (torchvision {trunk_params_ref:,}), "
              f"head parameters {count(head):,}, trunk output {outputs.get(backbone)} "
              f"(torchvision {ref_out})")
        for label, names in (("missing", missing), ("extra", extra), ("shape differs", shape_diff)):
            if names:
                print(f"  {label}: {names[:8]}{' ...' if len(names) > 8 else ''}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
