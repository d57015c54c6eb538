"""Stack.parameters / Stack.configure: one name reaches every component of a class."""

from __future__ import annotations

import numpy as np
import pytest

import taskqp
from taskqp.errors import ConfigError


def test_configure_sets_nested_components_and_validates(paper):
    st = taskqp.load_stack("paper_eq25", paper)  # DynamicRepulsion nested in LinkAvoidance
    assert st.parameters()["DynamicRepulsion.beta"] == 2.0
    st.configure({"DynamicRepulsion.beta": 3.0, "AdaptiveGain.k": (100, 100, 0)})
    (avoid,) = st.levels[1]
    assert avoid.repulsion.beta == 3.0
    np.testing.assert_array_equal(st.levels[0][0].gain.k, [100.0, 100.0, 0.0])
    assert isinstance(st.levels[0][0].gain.k, np.ndarray)  # re-validated, so converted
    with pytest.raises(ConfigError, match="DynamicRepulsion.beta = 0.5"):
        st.configure({"DynamicRepulsion.beta": 0.5})


def test_configure_names_the_valid_parameters(paper):
    st = taskqp.load_stack("qp", paper)
    with pytest.raises(ConfigError) as err:
        st.configure({"Repulsion.beta": 1.0})
    assert "PseudoDistance.bound" in str(err.value) and "Repulsion.beta" in str(err.value)


def test_checks_across_fields_see_every_new_value(paper):
    """bound and activation change together: validating after each would reject the pair."""
    st = taskqp.load_stack("qp", paper)
    st.configure({"PseudoDistance.bound": 9.0, "PseudoDistance.activation": 18.0})
    (pd,) = [c for c in st.constraints if type(c).__name__ == "PseudoDistance"]
    assert (pd.bound, pd.activation) == (9.0, 18.0)
