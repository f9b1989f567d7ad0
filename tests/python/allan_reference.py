"""allantools as the reference for accelcal's Allan deviation.

Reads a JSON request {"rate": Hz, "taus": [s], "channels": [[samples]], "alphas": [[int]]} and prints
{"channels": [{"taus", "adev", "alpha", "edf", "low", "high"}]}: allantools.oadev for frequency data,
its lag-1 noise identification (None below 30 averages), Greenhall's edf for the overlapping Allan
variance at the given alphas, and the 95 % chi-squared interval allantools computes from it.
"""
import json
import sys

import allantools
import numpy as np
from allantools import ci


def main():
    with open(sys.argv[1]) as f:
        request = json.load(f)
    rate = request["rate"]
    out = []
    for samples, alphas in zip(request["channels"], request["alphas"]):
        y = np.array(samples, dtype=float)
        taus, adev, _, _ = allantools.oadev(y, rate=rate, data_type="freq", taus=np.array(request["taus"]))
        ids, edfs, lows, highs = [], [], [], []
        for tau, dev, alpha in zip(taus, adev, alphas):
            m = int(round(tau * rate))
            if len(y) // m >= 30:
                ids.append(int(ci.autocorr_noise_id(y, m, data_type="freq")[0]))
            else:
                ids.append(None)
            edf = ci.edf_greenhall(alpha=alpha, d=2, m=m, N=len(y) + 1, overlapping=True, modified=False)
            low, high = ci.confidence_interval(dev, edf, ci=0.95)
            edfs.append(float(edf))
            lows.append(float(low))
            highs.append(float(high))
        out.append({"taus": taus.tolist(), "adev": adev.tolist(), "alpha": ids, "edf": edfs, "low": lows, "high": highs})
    json.dump({"channels": out}, sys.stdout)


if __name__ == "__main__":
    main()
