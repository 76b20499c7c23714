"""The multi-path skill model (after Liu et al. 2021), its losses and training (PyTorch).

One temporal encoder per stream (kinematics, gestures, visual when given): a linear projection,
two dilated 1-D convolutions and masked mean + max pooling. The paths' embeddings are
concatenated and fused by a small MLP into one embedding, from which one linear head per GRS item
regresses the item's normalized score (z-score over the training clips). Loss: the items' MSE with
equal weights plus ``contrastive_weight`` x a temporal contrastive loss (InfoNCE: two crops of one
clip at different times are each other's positive, the other clips' crops negatives). Training
sees random crops of ``crop_frames``; a clip's score is the length-weighted mean over its segments.
"""
from __future__ import annotations

import dataclasses
from typing import Dict, List, Optional, Sequence

import numpy as np


@dataclasses.dataclass
class HyperParameters:
    hidden: int = 32
    crop_frames: int = 192        # 6.4 s at 30 Hz: covers one simulated pause period
    epochs: int = 150
    crops_per_clip: int = 2
    learning_rate: float = 3e-3
    weight_decay: float = 1e-4
    contrastive_weight: float = 0.1
    temperature: float = 0.2
    min_segment_frames: int = 16
    dropout: float = 0.2
    # the first this many kinematic columns (the tip positions) are centred on each crop's mean:
    # where the tools happen to be says nothing of skill, and uncentred they let the model
    # recognise training clips instead of learning motion (seen: SROCC 0.39 -> see docs)
    centred_columns: int = 6

    def as_dict(self) -> Dict:
        return dataclasses.asdict(self)


def _torch():
    import torch
    return torch


def build_model(stream_dims: Sequence[int], n_items: int, hidden: int, dropout: float = 0.0):
    torch = _torch()
    nn = torch.nn

    class PathEncoder(nn.Module):
        def __init__(self, dim: int):
            super().__init__()
            self.project = nn.Linear(dim, hidden)
            self.conv1 = nn.Conv1d(hidden, hidden, 5, padding=2)
            self.conv2 = nn.Conv1d(hidden, hidden, 5, padding=4, dilation=2)

        def forward(self, x, mask):
            h = torch.relu(self.project(x)).transpose(1, 2)      # (B, H, T)
            h = torch.relu(self.conv1(h))
            h = torch.relu(self.conv2(h)) + h
            m = mask.unsqueeze(1)                                  # (B, 1, T)
            mean = (h * m).sum(2) / m.sum(2).clamp(min=1.0)
            peak = h.masked_fill(m == 0, -1e4).max(2).values
            return torch.cat([mean, peak], 1)                      # (B, 2H)

    class MultiPath(nn.Module):
        def __init__(self):
            super().__init__()
            self.paths = nn.ModuleList(PathEncoder(d) for d in stream_dims)
            self.fuse = nn.Sequential(nn.Dropout(dropout),
                                      nn.Linear(2 * hidden * len(stream_dims), hidden), nn.ReLU(),
                                      nn.Dropout(dropout))
            self.heads = nn.ModuleList(nn.Linear(hidden, 1) for _ in range(n_items))

        def forward(self, streams, mask):
            embedding = self.fuse(torch.cat([p(s, mask) for p, s in zip(self.paths, streams)], 1))
            scores = torch.cat([head(embedding) for head in self.heads], 1)
            return scores, embedding

    return MultiPath()


def contrastive_loss(embedding, clip_ids, temperature: float):
    """InfoNCE over crops: crops of the same clip are positives."""
    torch = _torch()
    z = torch.nn.functional.normalize(embedding, dim=1)
    similarity = z @ z.t() / temperature
    eye = torch.eye(len(z), dtype=torch.bool, device=z.device)
    similarity = similarity.masked_fill(eye, -1e4)
    positive = (clip_ids.unsqueeze(0) == clip_ids.unsqueeze(1)) & ~eye
    log_prob = similarity - torch.logsumexp(similarity, 1, keepdim=True)
    has_positive = positive.any(1)
    per_row = -(log_prob * positive).sum(1) / positive.sum(1).clamp(min=1)
    return per_row[has_positive].mean() if has_positive.any() else similarity.sum() * 0.0


class Normalizer:
    """Per-stream feature standardization and per-item label z-scores, from training clips."""

    def __init__(self, streams: Sequence[Sequence[np.ndarray]], labels: np.ndarray):
        self.mean = [np.concatenate(s).mean(0) for s in zip(*streams)]
        self.std = [np.concatenate(s).std(0) + 1e-6 for s in zip(*streams)]
        self.label_mean = labels.mean(0)
        self.label_std = labels.std(0) + 1e-6

    def features(self, clip_streams: Sequence[np.ndarray]) -> List[np.ndarray]:
        return [((s - m) / d).astype(np.float32) for s, m, d in zip(clip_streams, self.mean, self.std)]

    def labels(self, labels: np.ndarray) -> np.ndarray:
        return ((labels - self.label_mean) / self.label_std).astype(np.float32)

    def scores(self, normalized: np.ndarray) -> np.ndarray:
        return normalized * self.label_std + self.label_mean


def centre(streams: Sequence[np.ndarray], columns: int) -> List[np.ndarray]:
    """The kinematic stream (first) with its first ``columns`` centred on their mean."""
    if columns <= 0 or not len(streams[0]):
        return list(streams)
    kinematics = streams[0].copy()
    kinematics[:, :columns] -= kinematics[:, :columns].mean(0)
    return [kinematics] + list(streams[1:])


def _crops(clips, rng, hp: HyperParameters):
    """Random crops of every clip, padded to crop_frames: (streams, mask, clip ids)."""
    torch = _torch()
    n_streams = len(clips[0])
    batch = [[] for _ in range(n_streams)]
    masks, ids = [], []
    for clip_id, streams in enumerate(clips):
        frames = len(streams[0])
        for _ in range(hp.crops_per_clip):
            start = int(rng.integers(0, max(1, frames - hp.crop_frames + 1)))
            length = min(hp.crop_frames, frames - start)
            crop = centre([s[start:start + length] for s in streams], hp.centred_columns)
            for k in range(n_streams):
                padded = np.zeros((hp.crop_frames, streams[k].shape[1]), np.float32)
                padded[:length] = crop[k]
                batch[k].append(padded)
            mask = np.zeros(hp.crop_frames, np.float32)
            mask[:length] = 1.0
            masks.append(mask)
            ids.append(clip_id)
    return ([torch.from_numpy(np.stack(b)) for b in batch], torch.from_numpy(np.stack(masks)),
            torch.tensor(ids))


def train(clips: Sequence[Sequence[np.ndarray]], labels: np.ndarray, hp: HyperParameters,
          seed: int, device: str = "cpu"):
    """A trained model and its normalizer; ``clips``: per clip, its streams (frames, dim)."""
    torch = _torch()
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    normalizer = Normalizer(clips, labels)
    data = [normalizer.features(c) for c in clips]
    targets = torch.from_numpy(normalizer.labels(labels)).to(device)
    model = build_model([s.shape[1] for s in data[0]], labels.shape[1], hp.hidden,
                        hp.dropout).to(device)
    optimizer = torch.optim.AdamW(model.parameters(), lr=hp.learning_rate,
                                  weight_decay=hp.weight_decay)
    history = []
    model.train()
    for _ in range(hp.epochs):
        streams, mask, ids = _crops(data, rng, hp)
        streams = [s.to(device) for s in streams]
        mask, ids = mask.to(device), ids.to(device)
        predicted, embedding = model(streams, mask)
        regression = ((predicted - targets[ids]) ** 2).mean(0).mean()  # equal item weights
        loss = regression + hp.contrastive_weight * contrastive_loss(embedding, ids,
                                                                     hp.temperature)
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        history.append(float(loss.detach().cpu()))
    return model.eval(), normalizer, history


def predict(model, normalizer: Normalizer, clip_streams: Sequence[np.ndarray], segments,
            hp: HyperParameters, device: str = "cpu") -> np.ndarray:
    """A clip's item scores: the length-weighted mean of its segments' predictions."""
    torch = _torch()
    streams = normalizer.features(clip_streams)
    frames = len(streams[0])
    usable = [(a, b) for a, b in segments if b - a >= hp.min_segment_frames] or [(0, frames)]
    total, weight = 0.0, 0
    with torch.no_grad():
        for a, b in usable:
            x = [torch.from_numpy(s).unsqueeze(0).to(device)
                 for s in centre([s[a:b] for s in streams], hp.centred_columns)]
            mask = torch.ones(1, b - a, device=device)
            predicted, _ = model(x, mask)
            total = total + predicted[0].cpu().numpy() * (b - a)
            weight += b - a
    return normalizer.scores(total / weight)
