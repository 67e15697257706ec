"""generate -> train a scikit-learn model on dataset.parquet -> evaluate it on a held-out
rotor family, beside `rotordx evaluate` (the shipped model) on the same held-out data.

The training data come from datasets/specs/train.toml (five rotor families), the test data
from datasets/specs/heldout.toml, whose `overhung_fan` family is in no training spec: its
rows are the "machine never seen" score (STYLE.md 15). Both datasets are generated with a
reduced signal count, so the sklearn model sees far fewer machines than the shipped one
(20,000 signals); the point is the pipeline, not the number.

    python examples/python/train_and_evaluate.py --out /tmp/rdx-train-eval
"""

import argparse
import os
import pathlib
import shutil
import subprocess
import time

import numpy as np
import pandas as pd
from sklearn.ensemble import HistGradientBoostingClassifier
from sklearn.metrics import balanced_accuracy_score

import rotordx

REPO = pathlib.Path(__file__).resolve().parents[2]
CLASSES = ["tight", "slight", "moderate", "severe"]


def scores(truth: pd.Series, pred: np.ndarray) -> tuple[float, float]:
    """Four-class balanced accuracy and loose-vs-tight balanced accuracy."""
    four = balanced_accuracy_score(truth, pred)
    loose = balanced_accuracy_score(truth != "tight", pred != "tight")
    return four, loose


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(REPO / "target/train-and-evaluate"))
    ap.add_argument("--train-count", type=int, default=240)
    ap.add_argument("--test-count", type=int, default=120)
    ap.add_argument("--threads", type=int)
    ap.add_argument("--rotordx", default=os.environ.get("ROTORDX_BIN") or shutil.which("rotordx")
                    or str(REPO / "target/release/rotordx"))
    a = ap.parse_args()
    out = pathlib.Path(a.out)
    t0 = time.perf_counter()
    train_dir = rotordx.generate(str(REPO / "datasets/specs/train.toml"), str(out / "train"),
                                 threads=a.threads, count=a.train_count)
    test_dir = rotordx.generate(str(REPO / "datasets/specs/heldout.toml"), str(out / "heldout"),
                                threads=a.threads, count=a.test_count)
    t_gen = time.perf_counter() - t0
    train = pd.read_parquet(pathlib.Path(train_dir) / "dataset.parquet")
    test = pd.read_parquet(pathlib.Path(test_dir) / "dataset.parquet")
    # Held out means held out: the test spec has a family no training signal comes from.
    unseen = sorted(set(test["family"]) - set(train["family"]))
    assert unseen, "the held-out spec shares every family with the training spec"
    features = rotordx.FEATURE_NAMES
    clf = HistGradientBoostingClassifier(random_state=0, class_weight="balanced")
    clf.fit(train[features], train["severity"])
    pred = clf.predict(test[features])
    on_unseen = test["family"].isin(unseen).to_numpy()

    print(f"generated {len(train)} training and {len(test)} held-out signals in {t_gen:.0f} s")
    print(f"scikit-learn HistGradientBoosting on {len(train)} signals "
          f"({train['group'].nunique()} machines, families {', '.join(sorted(set(train['family'])))}):")
    for what, mask in (("all held-out signals", np.ones(len(test), bool)),
                       (f"unseen family ({', '.join(unseen)})", on_unseen)):
        four, loose = scores(test["severity"][mask], pred[mask])
        print(f"  {what:<34} n={mask.sum():>4}  four-class balanced {four:.3f}  "
              f"loose-vs-tight balanced {loose:.3f}")
    print("\nrotordx evaluate, the shipped model (trained on 20,000 signals of train.toml), "
          "on the same held-out dataset:")
    res = subprocess.run([a.rotordx, "evaluate", "--model", str(REPO / "models/classifiers/default.rdxm"),
                          "--dataset", test_dir], check=True, capture_output=True, text=True)
    print(res.stdout.rstrip())


if __name__ == "__main__":
    main()
