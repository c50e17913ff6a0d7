# Thin wrapper over CMake + CTest so the quick start is two commands.
#   make demo   install deps, build, run the end-to-end demo
#   make test   install deps, build, run every test
#   make image  build the container image with buildah and smoke-test it (scripts/build-image)
BUILD ?= build
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?=
# Let ccache reuse objects across checkouts (CI builds a fresh clone in another folder).
export CCACHE_BASEDIR := $(CURDIR)
export CCACHE_NOHASHDIR := 1

.PHONY: deps configure build test demo bench fuzz image clean

deps:
	bash scripts/install-deps

configure: deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS)

build: configure
	cmake --build $(BUILD) -j $(JOBS)

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS) --timeout 900

demo: build
	bash scripts/demo

fuzz:
	bash scripts/fuzz

bench: build
	bash scripts/bench

# Not part of `test`: a cold build inside the image (about half an hour on 2 cores).
image: deps
	bash scripts/build-image

clean:
	rm -rf $(BUILD)
