<?xml version="1.0"?>
<package format="2">
  <name>coman_drake_models</name>
  <version>0.1.0</version>
  <description>Simplified COMAN lower body, tilting platform and impact pendulum for coman_drake.</description>
  <maintainer email="coman-drake@example.org">coman_drake</maintainer>
  <license>BSD-3-Clause</license>
</package>
