"""postproc.base.formatting: the one value ± error of every page's cell, and a command's refusal."""
import math

import pytest

from postproc.base.formatting import pm, refuses


def test_a_value_and_its_error_to_the_decimals_asked():
    assert pm(0.15467, 0.01812) == "0.155 ± 0.018"
    assert pm(4300.4, 289.2, 0) == "4300 ± 289"


def test_an_error_that_would_round_to_zero_keeps_its_first_significant_digit():
    assert pm(1.0404, 0.0043) == "1.040 ± 0.004"
    assert pm(76.371, 0.034, 1) == "76.37 ± 0.03"


def test_digits_none_gives_the_errors_second_significant_digit_or_the_units():
    assert pm(4300.4, 289.2, None) == "4300 ± 289"
    assert pm(6.4987, 0.5612, None) == "6.50 ± 0.56"
    assert pm(0.0123, 0.00047, None) == "0.01230 ± 0.00047"


def test_without_a_finite_error_the_value_alone_and_without_a_value_a_dash():
    assert pm(3.14159, math.nan) == "3.142"
    assert pm(3.14159, None, 1) == "3.1"
    assert pm(math.inf, 0.1) == "–" and pm(None, 0.1) == "–"


def test_a_refusal_prints_its_reason_and_exits_1_and_nothing_else_is_swallowed(capsys):
    @refuses(KeyError, ValueError)
    def main(argv=None):
        if argv == ["bad"]:
            raise ValueError("data/x: no dataset.json")
        if argv == ["bug"]:
            raise ZeroDivisionError("a bug")
        return 0

    assert main([]) == 0
    assert main(["bad"]) == 1 and capsys.readouterr().err == "error: data/x: no dataset.json\n"
    with pytest.raises(ZeroDivisionError):
        main(["bug"])
