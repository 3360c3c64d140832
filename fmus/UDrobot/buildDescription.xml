<?xml version="1.0" encoding="UTF-8"?>
<!-- How to compile the FMI 3.0 FMU from its sources/ folder (the FMI 2.0 FMU lists its
     sources in modelDescription.xml, <CoSimulation><SourceFiles>).  DISABLE_PREFIX: a
     shared library exports the FMI 3 functions without the "UDrobot_" prefix. -->
<fmiBuildDescription fmiVersion="3.0">
  <BuildConfiguration modelIdentifier="UDrobot" description="UDrobot plant, FMI 3.0 Co-Simulation">
    <SourceFileSet language="C99">
      <SourceFile name="model.c"/>
      <SourceFile name="dynamics.c"/>
      <SourceFile name="instance.c"/>
      <SourceFile name="fmi3Functions.c"/>
      <PreprocessorDefinition name="DISABLE_PREFIX"/>
    </SourceFileSet>
  </BuildConfiguration>
</fmiBuildDescription>
