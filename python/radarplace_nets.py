"""The radarplace embedding network in PyTorch, parameter-for-parameter the C++ one.

    vgg19      torchvision's VGG-19 `features` + `avgpool` (first conv: 1 input channel)
    resnet152  torchvision's ResNet-152 up to `avgpool` (conv1: 1 input channel)
    lite       five conv3x3+ReLU+maxpool stages 16-32-64-128-128, adaptive 4x4 pool
    ring       the image resampled to W azimuths x W/2 rings, the lite widths with
               azimuth-circular convolutions, then max and mean over azimuth
    head       `classifier` = fc6 -> ReLU -> Dropout -> fc7 -> ReLU -> Dropout, or
               "projection" = fc6 -> ReLU -> Dropout -> fc7; L2-normalised

State-dict names are torchvision's, so `torch.load("weights.pt")` from a model folder
loads with `load_state_dict` (strict). The scripted module exposes `trunk(x)` and
`head(features, stochastic)`, the convention docs/model-format.md describes.
"""
import torch
import torch.nn as nn
import torch.nn.functional as F
import torchvision

LITE_LAYERS = [16, 0, 32, 0, 64, 0, 128, 0, 128, 0]
RING_CHANNELS = [16, 32, 64, 128, 128]
RING_RANGE_POOL = [2, 2, 2, 1, 1]


def _ring_features():
    layers, cin = [], 1
    for c, rp in zip(RING_CHANNELS, RING_RANGE_POOL):
        layers += [nn.Conv2d(cin, c, 3, padding=(0, 1)), nn.ReLU(inplace=True),
                   nn.MaxPool2d((2, rp), (2, rp))]
        cin = c
    return nn.Sequential(*layers), cin


def _polar_grid(azimuths: int, rings: int) -> torch.Tensor:
    """grid_sample coordinates [1, A, R, 2]: azimuth clockwise from row 0 (ahead)."""
    theta = 2.0 * torch.pi * torch.arange(azimuths, dtype=torch.float64) / azimuths
    rho = (torch.arange(rings, dtype=torch.float64) + 0.5) / rings
    x = rho[None, :] * torch.sin(theta)[:, None]
    y = -rho[None, :] * torch.cos(theta)[:, None]
    return torch.stack([x, y], dim=-1).float()[None]


def _lite_features():
    layers, cin = [], 1
    for c in LITE_LAYERS:
        if c == 0:
            layers.append(nn.MaxPool2d(2, 2))
        else:
            layers += [nn.Conv2d(cin, c, 3, padding=1), nn.ReLU(inplace=True)]
            cin = c
    return nn.Sequential(*layers), cin


class EmbeddingNet(nn.Module):
    def __init__(self, backbone: str, dim: int, dropout: float, head: str = "classifier",
                 width: int = 128):
        super().__init__()
        self.backbone = backbone
        self.p = float(dropout)
        self.is_resnet = backbone == "resnet152"
        self.is_ring = backbone == "ring"
        if head not in ("classifier", "projection"):
            raise ValueError(f"head: expected classifier or projection, got {head!r}")
        self.projection = head == "projection"
        # Not part of the state dict: the C++ network computes it too.
        self.register_buffer("polar_grid", _polar_grid(width, width // 2) if self.is_ring
                             else torch.zeros(1, 1, 1, 2), persistent=False)
        if backbone == "vgg19":
            vgg = torchvision.models.vgg19(weights=None)
            vgg.features[0] = nn.Conv2d(1, 64, 3, padding=1)
            self.features, self.avgpool = vgg.features, vgg.avgpool
            feature_dim = 512 * 7 * 7
        elif backbone == "lite":
            self.features, channels = _lite_features()
            self.avgpool = nn.AdaptiveAvgPool2d(4)
            feature_dim = channels * 4 * 4
        elif backbone == "ring":
            self.features, channels = _ring_features()
            self.avgpool = nn.Identity()
            feature_dim = 2 * channels * (width // 2 // 8)
        elif backbone == "resnet152":
            r = torchvision.models.resnet152(weights=None)
            r.conv1 = nn.Conv2d(1, 64, 7, 2, 3, bias=False)
            self.conv1, self.bn1, self.relu, self.maxpool = r.conv1, r.bn1, r.relu, r.maxpool
            self.layer1, self.layer2, self.layer3, self.layer4 = r.layer1, r.layer2, r.layer3, r.layer4
            self.avgpool = r.avgpool
            feature_dim = 2048
        else:
            raise ValueError(f"backbone: expected vgg19, resnet152, lite or ring, got {backbone!r}")
        if not self.is_resnet:
            # Keep TorchScript happy: the resnet-only attributes exist on every instance.
            self.conv1 = nn.Identity()
            self.bn1 = nn.Identity()
            self.relu = nn.Identity()
            self.maxpool = nn.Identity()
            self.layer1 = nn.Identity()
            self.layer2 = nn.Identity()
            self.layer3 = nn.Identity()
            self.layer4 = nn.Identity()
        else:
            self.features = nn.Identity()
        self.feature_dim = feature_dim
        self.classifier = nn.Sequential(
            nn.Linear(feature_dim, dim), nn.ReLU(inplace=True), nn.Dropout(dropout),
            nn.Linear(dim, dim), nn.ReLU(inplace=True), nn.Dropout(dropout))

    @torch.jit.export
    def trunk(self, x: torch.Tensor) -> torch.Tensor:
        if self.is_ring:
            grid = self.polar_grid.expand(x.size(0), -1, -1, -1)
            x = F.grid_sample(x, grid, mode="bilinear", padding_mode="zeros", align_corners=True)
            for i, layer in enumerate(self.features):
                if i % 3 == 0:  # a convolution: azimuth wraps around
                    x = torch.cat([x[:, :, -1:], x, x[:, :, :1]], 2)
                x = layer(x)
            return torch.flatten(torch.cat([x.amax(2), x.mean(2)], 1), 1)
        if self.is_resnet:
            x = self.maxpool(self.relu(self.bn1(self.conv1(x))))
            x = self.layer4(self.layer3(self.layer2(self.layer1(x))))
        else:
            x = self.features(x)
        return torch.flatten(self.avgpool(x), 1)

    @torch.jit.export
    def head(self, features: torch.Tensor, stochastic: bool) -> torch.Tensor:
        x = F.relu(self.classifier[0](features))
        x = torch.dropout(x, self.p, stochastic)
        x = self.classifier[3](x)
        if not self.projection:
            x = torch.dropout(F.relu(x), self.p, stochastic)
        return F.normalize(x, p=2.0, dim=1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.head(self.trunk(x), self.training)


def build(manifest: dict) -> EmbeddingNet:
    """The network a model.json describes (weights not loaded)."""
    return EmbeddingNet(manifest["backbone"], int(manifest["dim"]), float(manifest["dropout"]),
                        manifest.get("head", "classifier"), int(manifest.get("width", 128)))
