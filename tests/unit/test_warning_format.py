"""flexlink's validity warnings print as one clean line (no file:line prefix, no echo of the
caller's source line); other warnings keep Python's format."""
import warnings

import flexlink  # noqa: F401  (installs the format)
from flexlink.errors import FlexlinkValidityWarning


def test_validity_warnings_are_one_line_and_others_keep_pythons_format():
    text = warnings.formatwarning("link 'arm': strain 2 %", FlexlinkValidityWarning, __file__, 9)
    assert text == "FlexlinkValidityWarning: link 'arm': strain 2 %\n"
    other = warnings.formatwarning("something", UserWarning, __file__, 9)
    assert __file__ in other and "UserWarning: something" in other
