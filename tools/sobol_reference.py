"""Reference Sobol' points for src/montecarlo/sobol.rs, from SciPy.

    python3 tools/sobol_reference.py      # from the repository root (pip install scipy)

Writes tests/data/sobol_scipy.csv: the first 1024 points of
scipy.stats.qmc.Sobol(d=31, scramble=False) (Joe and Kuo's direction
numbers, gray-code order), one row per point, each coordinate as the integer
x * 2^30 (SciPy draws 30 bits), with a header naming the SciPy version.
"""
import scipy
from scipy.stats import qmc

D = 31
N = 1024


def main():
    pts = qmc.Sobol(d=D, scramble=False).random(N)
    with open("tests/data/sobol_scipy.csv", "w") as f:
        f.write(f"# scipy {scipy.__version__} qmc.Sobol(d={D}, scramble=False).random({N}) * 2^30\n")
        for row in pts:
            f.write(",".join(str(int(round(x * 2**30))) for x in row) + "\n")
    print(f"wrote tests/data/sobol_scipy.csv: {N} points x {D} dimensions (scipy {scipy.__version__})")


if __name__ == "__main__":
    main()
