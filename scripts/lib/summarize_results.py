"""Prints one line per failed test case and the closing 'N passed, N failed, N skipped' line.

Reads every JUnit XML file below the given folder (gtest and rostest both write them). Exits 1
when anything failed or errored, or when no test ran at all.
"""
import pathlib
import sys
import xml.etree.ElementTree as ElementTree


def main(folder):
    passed = failed = skipped = 0
    for path in sorted(pathlib.Path(folder).rglob("*.xml")):
        try:
            root = ElementTree.parse(path).getroot()
        except ElementTree.ParseError as error:
            print(f"unreadable result file {path}: {error}")
            failed += 1
            continue
        # rostest writes a wrapper file per launch beside the test's own results: its single
        # case passes when the test node ran; count it only when it failed (e.g. a crash).
        wrapper = path.name.startswith("rostest-")
        for case in root.iter("testcase"):
            name = f"{case.get('classname')}.{case.get('name')}"
            if case.find("failure") is not None or case.find("error") is not None:
                failed += 1
                print(f"FAILED: {name} ({path.name})")
            elif case.find("skipped") is not None or case.get("status") == "notrun" or case.get("result") == "skipped":
                skipped += 1
            elif not wrapper:
                passed += 1
    print(f"{passed} passed, {failed} failed, {skipped} skipped")
    return 1 if failed or passed == 0 else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
