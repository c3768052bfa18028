#!/usr/bin/env python3
"""Independent reference values for lce-eval (issue 2), computed OUTSIDE lce.h with mpmath at
40 significant digits: energies from the paper's formulas (eigenvalues by mpmath's own symmetric
eigen-solver), PK1 stresses by mpmath numerical differentiation of those energies (not from
lce.h's analytic stress formulas). Output: tests/data/eval_ref.txt, one case per line:
    <lce-eval options> | F11..F33 | W P11..P33
Re-run: python3 tools/eval_reference.py > tests/data/eval_ref.txt  (needs mpmath only)."""
import random
import mpmath as mp

mp.mp.dps = 40
random.seed(20261212)

def mat(F): return mp.matrix(3, 3) if F is None else mp.matrix([[F[3*i+j] for j in range(3)] for i in range(3)])

def W_of(law, F, mu, ls, al, f, n0, B):
    F = mat(F)
    if B is not None:
        J = mp.det(F)
        Fb = F / mp.cbrt(J)
        return W_of(law, [Fb[i, j] for i in range(3) for j in range(3)], mu, ls, al, f, n0, None) + B / 2 * (J - 1) ** 2
    Bm = F * F.T
    trB = sum(Bm[i, i] for i in range(3))
    n = mp.matrix(n0)
    if law == 'nh':
        return mu / 2 * trB
    if law == 'nh-spont':
        G = (1 / ls ** 2 - ls) * (n * n.T) + ls * mp.eye(3)
        X = F * G * F.T
        return mu / 2 * sum(X[i, i] for i in range(3))
    if law == 'ideal':
        E, _ = mp.eigsy(Bm)
        s2 = sorted([E[i] for i in range(3)])
        Wl = mu / 2 * (ls * s2[0] + ls * s2[1] + s2[2] / ls ** 2)
    else:  # ni (any f: the mixture f W_NI + (1-f) W_NH)
        Fn = F * n
        M = (ls ** -3 - 1) * Bm + al * (Bm - Fn * Fn.T)
        E, _ = mp.eigsy(M)
        Wl = mu * ls / 2 * (trB + min(E[i] for i in range(3)))
    return f * Wl + (1 - f) * mu / 2 * trB

def director_gap(law, F, ls, al, n0):
    F = mat(F)
    Bm = F * F.T
    if law == 'ideal':
        E, _ = mp.eigsy(Bm); e = sorted([E[i] for i in range(3)])
        return (e[2] - e[1]) / e[2]
    if law == 'ni':
        n = mp.matrix(n0); Fn = F * n
        E, _ = mp.eigsy((ls ** -3 - 1) * Bm + al * (Bm - Fn * Fn.T)); e = sorted([E[i] for i in range(3)])
        return (e[1] - e[0]) / (abs(e[0]) + abs(e[2]))
    return 1

def rot():
    q = [random.gauss(0, 1) for _ in range(4)]; s = sum(x * x for x in q) ** 0.5
    w, x, y, z = [v / s for v in q]
    return [1-2*(y*y+z*z), 2*(x*y-w*z), 2*(x*z+w*y), 2*(x*y+w*z), 1-2*(x*x+z*z), 2*(y*z-w*x),
            2*(x*z-w*y), 2*(y*z+w*x), 1-2*(x*x+y*y)]

def mul(a, b): return [sum(a[3*i+k] * b[3*k+j] for k in range(3)) for i in range(3) for j in range(3)]

def randF(J):
    while True:
        s1 = 0.3 * (4 / 0.3) ** random.random(); s2 = 0.3 * (4 / 0.3) ** random.random(); s3 = J / (s1 * s2)
        if 0.3 <= s3 <= 4: break
    D = [s1, 0, 0, 0, s2, 0, 0, 0, s3]
    return [float(v) for v in mul(mul(rot(), D), rot())]

cases = []
hard = [[1, 0, 0, 0, 1, 0, 0, 0, 1], [2, 0, 0, 0, 2 ** -0.5, 0, 0, 0, 2 ** -0.5],
        [10, 0, 0, 0, 0.1, 0, 0, 0, 1], [1, 0.5, 0, 0, 1, 0, 0, 0, 1], [0.5, 0, 0, 0, 2, 0, 0, 0, 1],
        [1.2, 0.1, -0.3, 0.05, 0.9, 0.2, -0.1, 0.0, 1.05]]
configs = [
    ('nh', dict()), ('nh-spont', dict(n0=(0.0, 0.6, 0.8))), ('ideal', dict()), ('ni', dict()),
    ('ni', dict(ls=1.5, al=0.3, n0=(0.48, 0.6, 0.64))), ('ni', dict(f=0.6)), ('ni', dict(al=0.0)),
]
for law, kw in configs:
    for bulk in (None, 100.0):
        mu = kw.get('mu', 1.0); ls = kw.get('ls', 2.0); al = kw.get('al', 0.05); f = kw.get('f', 1.0)
        n0 = kw.get('n0', (1.0, 0.0, 0.0))
        Fs = [h for h in hard] + [randF(1.0 if bulk is None else 0.5 * 4 ** random.random()) for _ in range(6)]
        for F in Fs:
            if director_gap(law, F, ls, al, n0) < 1e-3:
                continue
            W = W_of(law, F, mu, ls, al, f, n0, bulk)
            P = []
            for k in range(9):
                def g(x, k=k):
                    G = list(F); G[k] = x
                    return W_of(law, G, mu, ls, al, f, n0, bulk)
                P.append(mp.diff(g, mp.mpf(F[k])))
            # only the options the law reads (lce-eval refuses options without effect)
            opts = '--law %s' % law
            if law != 'nh': opts += ' --lambda-s %r' % ls
            if law == 'ni': opts += ' --alpha %r' % al
            if law in ('ideal', 'ni'): opts += ' --f %r' % f
            if law in ('nh-spont', 'ni'): opts += ' --n0 %r,%r,%r' % n0
            if bulk is not None: opts += ' --bulk %r' % bulk
            cases.append('%s | %s | %s' % (opts, ' '.join(repr(x) for x in F),
                                            ' '.join(mp.nstr(v, 20) for v in [W] + P)))
print('# reference values from tools/eval_reference.py (mpmath, 40 digits, P by numerical differentiation)')
for c in cases: print(c)
