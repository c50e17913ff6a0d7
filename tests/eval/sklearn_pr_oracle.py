#!/usr/bin/python3
"""Oracle for the precision-recall metrics: reads "distance,label" lines, prints
sklearn's precision_recall_curve (score = -distance), auc and average precision."""
import sys

import numpy as np
from sklearn.metrics import auc, average_precision_score, precision_recall_curve


def main(path):
    data = np.loadtxt(path, delimiter=",", ndmin=2)
    distance, label = data[:, 0], data[:, 1].astype(int)
    precision, recall, thresholds = precision_recall_curve(label, -distance)
    print(f"auc {auc(recall, precision):.12f}")
    print(f"ap {average_precision_score(label, -distance):.12f}")
    # precision/recall end with the appended (P=1, R=0) point, which has no threshold.
    for p, r, t in zip(precision[:-1], recall[:-1], thresholds):
        print(f"point {-t:.9g} {p:.12f} {r:.12f}")


if __name__ == "__main__":
    main(sys.argv[1])
