"""Arguments of the JAX refinement (identification.refine.refine_fit) are checked before any work."""

import numpy as np
import pytest

from identification.refine import refine_fit


@pytest.mark.parametrize("kw, match", [
    (dict(max_iter=2.5), "max_iter must be an integer >= 0"),
    (dict(max_iter=-1), "max_iter must be an integer >= 0"),
    (dict(tol=-1e-3), "tol must be a finite non-negative number"),
    (dict(tol=np.nan), "tol must be a finite non-negative number"),
    (dict(lam0=0.0), "lam0 must be a finite positive number"),
])
def test_fractional_or_negative_settings_are_refused(kw, match):
    with pytest.raises(ValueError, match=match):
        refine_fit(object(), "l2", **kw)
