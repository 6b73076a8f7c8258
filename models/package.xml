<?xml version="1.0"?>
<package format="2">
  <name>erg_drake_models</name>
  <version>0.1.0</version>
  <description>Franka Emika Panda model (Gaz et al. 2019 inertias, Franka's collision hulls as visuals) and payload variants for erg_drake.</description>
  <maintainer email="erg_drake@example.invalid">erg_drake</maintainer>
  <license>BSD-3-Clause</license>
</package>
