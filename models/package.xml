<?xml version="1.0"?>
<package format="2">
  <name>rmfc</name>
  <version>0.1.0</version>
  <description>Model files of rmfc (resolved motion force control on Drake).</description>
  <maintainer email="rmfc@example.invalid">rmfc</maintainer>
  <license>BSD-3-Clause</license>
</package>
