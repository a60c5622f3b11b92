<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="servo_plant" guid="{5e7a3b1c-2d4f-4e6a-9b8c-0d1e2f3a4b5c}"
  description="Six second-order joint servos: y'' = omega^2 (u - y) - 2 zeta omega y' (a scanpost test plant)"
  generationTool="hand-written" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="servo_plant" canHandleVariableCommunicationStepSize="true"
    canNotUseMemoryManagementFunctions="true">
    <SourceFiles>
      <File name="servo_plant.c"/>
    </SourceFiles>
  </CoSimulation>
  <UnitDefinitions>
    <Unit name="rad">
      <BaseUnit rad="1"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit rad="1" s="-1"/>
    </Unit>
  </UnitDefinitions>
  <ModelVariables>
    <ScalarVariable name="u1" valueReference="1" causality="input" variability="continuous" description="commanded joint 1">
      <Real unit="rad" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="u2" valueReference="2" causality="input" variability="continuous" description="commanded joint 2">
      <Real unit="rad" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="u3" valueReference="3" causality="input" variability="continuous" description="commanded joint 3">
      <Real unit="rad" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="u4" valueReference="4" causality="input" variability="continuous" description="commanded joint 4">
      <Real unit="rad" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="u5" valueReference="5" causality="input" variability="continuous" description="commanded joint 5">
      <Real unit="rad" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="u6" valueReference="6" causality="input" variability="continuous" description="commanded joint 6">
      <Real unit="rad" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="y1" valueReference="11" causality="output" variability="continuous" initial="calculated" description="measured joint 1">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="y2" valueReference="12" causality="output" variability="continuous" initial="calculated" description="measured joint 2">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="y3" valueReference="13" causality="output" variability="continuous" initial="calculated" description="measured joint 3">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="y4" valueReference="14" causality="output" variability="continuous" initial="calculated" description="measured joint 4">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="y5" valueReference="15" causality="output" variability="continuous" initial="calculated" description="measured joint 5">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="y6" valueReference="16" causality="output" variability="continuous" initial="calculated" description="measured joint 6">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="omega" valueReference="21" causality="parameter" variability="fixed" initial="exact" description="natural frequency of the servos">
      <Real unit="rad/s" start="50.0"/>
    </ScalarVariable>
    <ScalarVariable name="zeta" valueReference="22" causality="parameter" variability="fixed" initial="exact" description="damping ratio of the servos">
      <Real start="1.0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="12" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="7" dependencies="1"/>
      <Unknown index="8" dependencies="2"/>
      <Unknown index="9" dependencies="3"/>
      <Unknown index="10" dependencies="4"/>
      <Unknown index="11" dependencies="5"/>
      <Unknown index="12" dependencies="6"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
