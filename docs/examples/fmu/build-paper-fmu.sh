#!/bin/sh
# Builds the paper's loop plant as an FMI 2.0 Model Exchange FMU (the project's own test
# plant, tests/fmi) into FILE.fmu: what a modelling tool's FMU export makes, by hand.
#   sh docs/examples/fmu/build-paper-fmu.sh paper-plant.fmu
set -eu
out=${1:?usage: build-paper-fmu.sh FILE.fmu}
src=$(cd "$(dirname "$0")/../../../tests/fmi" && pwd)
stage=$(mktemp -d)
trap 'rm -rf "$stage"' EXIT
mkdir -p "$stage/binaries/linux64"
cp "$src/paper-fmi2.xml" "$stage/modelDescription.xml"
# The binary exports the FMI 2.0 functions under their plain names (fmi2Instantiate, ...).
${CC:-cc} -std=c11 -O2 -shared -fPIC -fvisibility=hidden -DFMI_VERSION=2 -DMODEL_HEADER='"paper_plant.h"' \
  -I"$src" "$src/test_fmu.c" -o "$stage/binaries/linux64/HsPaper2.so"
case $out in /*) abs=$out ;; *) abs=$(pwd)/$out ;; esac
(cd "$stage" && cmake -E tar cf "$abs" --format=zip modelDescription.xml binaries)
