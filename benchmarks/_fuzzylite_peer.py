"""Timings of pyfuzzylite on an FLL engine; runs inside ``.venv-peers`` (numpy<2), never in the project's env.

Usage: ``python _fuzzylite_peer.py ENGINE.fll INPUTS.npy`` → JSON on stdout: ``single_us`` (median over runs of
the mean time per evaluation of distinct scalar inputs), ``batch_per_s`` (one vectorised call on every row),
``outputs`` (the batch outputs, for the error column). Input names are read from the engine, in order.
"""

import json
import statistics
import sys
import time

import fuzzylite as fl
import numpy as np


def main() -> None:
    engine = fl.FllImporter().from_file(sys.argv[1])
    x = np.load(sys.argv[2])
    inputs, output = engine.input_variables, engine.output_variables[0]

    def one(row):
        for var, v in zip(inputs, row, strict=True):
            var.value = float(v)
        engine.process()
        return output.value

    singles = x[:200]
    runs = []
    for _ in range(3):
        t0 = time.perf_counter()
        for row in singles:
            one(row)
        runs.append((time.perf_counter() - t0) / len(singles) * 1e6)
    for k, var in enumerate(inputs):
        var.value = x[:, k]
    t0 = time.perf_counter()
    engine.process()
    rate = x.shape[0] / (time.perf_counter() - t0)
    out = np.atleast_1d(np.asarray(output.value, dtype=float))
    print(json.dumps({"single_us": statistics.median(runs), "batch_per_s": rate, "outputs": out.tolist(),
                      "version": fl.__version__}))


if __name__ == "__main__":
    main()
