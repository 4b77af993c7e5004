#!/usr/bin/env python3
"""tools/mutate --refit: a fragment that only moved by whitespace (as clang-format moves it) is re-anchored on
the line that holds its mutated characters; anything else is left for a hand fix. The expected fragments are
written by hand from the reformatted text, not taken from the tool's output."""
import importlib.machinery
import importlib.util
import os
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
loader = importlib.machinery.SourceFileLoader("mutate", os.path.join(ROOT, "tools", "mutate"))
spec = importlib.util.spec_from_loader("mutate", loader)
mutate = importlib.util.module_from_spec(spec)
loader.exec_module(mutate)

# A statement clang-format broke after the '=' and re-spaced a trailing comment.
TEXT = """double f(double T, int n_u) {
  const double discrete =
      zoh(spec.continuous, spec.sample_time_s / n_u, spec.delay_s);
  p[i + 1] += B[i] / h2;  // (1/h2) B(p)
  if (!at_stop)
    ++hits;
  return discrete;
}
"""


class Refit(unittest.TestCase):
    def test_a_deletion_is_refitted_on_its_line_with_its_space(self):
        find = "const double discrete = zoh(spec.continuous, spec.sample_time_s / n_u, spec.delay_s);"
        replace = "const double discrete = zoh(spec.continuous, spec.sample_time_s, spec.delay_s);"
        self.assertEqual(mutate.refit_fragment(TEXT, find, replace),
                         ("zoh(spec.continuous, spec.sample_time_s / n_u, spec.delay_s);",
                          "zoh(spec.continuous, spec.sample_time_s, spec.delay_s);"))

    def test_respaced_comment_keeps_the_new_spacing(self):
        self.assertEqual(mutate.refit_fragment(TEXT, "p[i + 1] += B[i] / h2;    // (1/h2) B(p)",
                                               "p[i + 1] += B[i] * h2;    // (1/h2) B(p)"),
                         ("p[i + 1] += B[i] / h2;  // (1/h2) B(p)", "p[i + 1] += B[i] * h2;  // (1/h2) B(p)"))

    def test_a_deleted_guard_now_on_its_own_line(self):
        self.assertEqual(mutate.refit_fragment(TEXT, "if (!at_stop) ++hits;", "++hits;"), ("if (!at_stop)", ""))

    def test_no_match_or_a_part_that_is_not_unique_is_left_for_a_hand_fix(self):
        new, why = mutate.refit_fragment(TEXT, "return other;", "return 0;")
        self.assertIsNone(new)
        self.assertIn("0 places match", why)
        new, why = mutate.refit_fragment(TEXT + "  ++hits;\n", "if (!at_stop) ++hits;", "if (at_stop) ++hits;")
        self.assertIsNotNone(new)  # the mutated '!' is on the guard's line, which is unique
        new, why = mutate.refit_fragment(TEXT + "  if (!at_stop)\n", "if (!at_stop) ++hits;", "if (at_stop) ++hits;")
        self.assertIsNone(new)
        self.assertIn("occurs 2 times", why)


if __name__ == "__main__":
    unittest.main()
