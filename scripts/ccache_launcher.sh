#!/usr/bin/env bash
# Prints the CMake compiler launcher that compiles through ccache with paths taken relative to
# ROOT (so a new clone reuses an earlier clone's objects), or nothing when ccache is missing or
# NGDF_CCACHE=0. Usage: scripts/ccache_launcher.sh ROOT
if [[ ${NGDF_CCACHE:-1} == 1 ]] && command -v ccache >/dev/null; then
  echo "env;CCACHE_BASEDIR=$1;CCACHE_NOHASHDIR=1;ccache"
fi
