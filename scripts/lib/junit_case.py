"""Writes a one-test JUnit XML file, so checks that are not gtests or rostests are counted too.

Usage: junit_case.py OUT_XML SUITE NAME (pass|fail|skip) [MESSAGE_FILE]
"""
import sys
from xml.sax.saxutils import escape, quoteattr

out, suite, name, status = sys.argv[1:5]
detail = open(sys.argv[5], errors="replace").read()[-20000:] if len(sys.argv) > 5 else ""
failure = f"<failure message={quoteattr(name + ' failed')}>{escape(detail)}</failure>" if status == "fail" else ""
skipped = f"<skipped message={quoteattr(detail.strip()[-1000:])}/>" if status == "skip" else ""
with open(out, "w") as f:
    f.write(f'<?xml version="1.0" encoding="UTF-8"?>\n<testsuite name={quoteattr(suite)} tests="1" '
            f'failures="{1 if failure else 0}"><testcase classname={quoteattr(suite)} name={quoteattr(name)}>'
            f"{failure}{skipped}</testcase></testsuite>\n")
