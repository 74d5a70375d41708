# Convenience targets; every one does its own setup.
.PHONY: all build test fuzz demo bench extension clean

all: build

build:
	bash scripts/setup.sh && bash scripts/build.sh

test:
	bash scripts/test.sh

# The long fuzzing run: an hour per target under ASan + UBSan (docs/robustness.md).
fuzz:
	bash scripts/setup.sh && bash scripts/fuzz.sh 3600

demo:
	bash scripts/demo.sh

bench:
	bash scripts/bench.sh

# The Blender extension zip and its wheel in dist/ (docs/install.md): scikit-build-core builds the
# wheel in build-wheel/ (not build/), auditwheel repairs it.
extension:
	bash scripts/setup.sh && .venv/bin/python scripts/build_extension.py

clean:
	rm -rf build build-san build-wheel dist output
