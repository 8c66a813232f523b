<?xml version="1.0"?>
<package format="2">
  <name>drake_mmimit</name>
  <version>0.1.0</version>
  <description>Models of drake_mmimit: the iCub left arm and a piano keyboard.</description>
  <maintainer email="drake-mmimit@example.org">drake_mmimit developers</maintainer>
  <license>BSD-3-Clause</license>
</package>
