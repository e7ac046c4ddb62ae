<?xml version="1.0" encoding="UTF-8"?>
<!-- Example of the project's native FMI 2 wrapper (build/native/fmi2/example/oscillator.c).
     The LogCategories are the wrapper's: every native FMU lists these four. -->
<fmiModelDescription
  fmiVersion="2.0"
  modelName="Oscillator"
  guid="{5f3b8a52-6c1e-4d0b-9a57-2f7e0c1d9b43}"
  description="Damped oscillator: x' = v, v' = F - 2 zeta omega v - omega^2 x; counts the zero crossings of x"
  generationTool="gnt-fmu native FMI 2 wrapper"
  variableNamingConvention="structured"
  numberOfEventIndicators="1">

  <ModelExchange
    modelIdentifier="Oscillator"
    needsExecutionTool="false"
    completedIntegratorStepNotNeeded="true"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="false"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    providesDirectionalDerivative="false"/>

  <CoSimulation
    modelIdentifier="Oscillator"
    needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false"
    maxOutputDerivativeOrder="0"
    canRunAsynchronuously="false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="false"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    providesDirectionalDerivative="false"/>

  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="m2/s2"><BaseUnit m="2" s="-2"/></Unit>
    <Unit name="rad/s"><BaseUnit s="-1" rad="1"/></Unit>
    <Unit name="1"><BaseUnit/></Unit>
  </UnitDefinitions>

  <LogCategories>
    <Category name="logEvents" description="Events and debug messages (on request)"/>
    <Category name="logStatusWarning" description="Messages of calls that return fmi2Warning"/>
    <Category name="logStatusDiscard" description="Messages of calls that return fmi2Discard"/>
    <Category name="logStatusError" description="Messages of calls that return fmi2Error"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.01"/>

  <ModelVariables>
    <!-- 1 --> <ScalarVariable name="time" valueReference="0" causality="independent" variability="continuous"
                description="Simulation time"><Real unit="s"/></ScalarVariable>
    <!-- 2 --> <ScalarVariable name="x" valueReference="1" causality="output" variability="continuous" initial="exact"
                description="Position"><Real unit="m" start="1"/></ScalarVariable>
    <!-- 3 --> <ScalarVariable name="der(x)" valueReference="2" causality="local" variability="continuous"
                initial="calculated"><Real unit="m/s" derivative="2"/></ScalarVariable>
    <!-- 4 --> <ScalarVariable name="v" valueReference="3" causality="output" variability="continuous" initial="exact"
                description="Velocity"><Real unit="m/s" start="0"/></ScalarVariable>
    <!-- 5 --> <ScalarVariable name="der(v)" valueReference="4" causality="local" variability="continuous"
                initial="calculated"><Real unit="m/s2" derivative="4"/></ScalarVariable>
    <!-- 6 --> <ScalarVariable name="omega" valueReference="5" causality="parameter" variability="fixed" initial="exact"
                description="Natural angular frequency (> 0)"><Real unit="rad/s" start="2" min="0"/></ScalarVariable>
    <!-- 7 --> <ScalarVariable name="zeta" valueReference="6" causality="parameter" variability="tunable" initial="exact"
                description="Damping ratio (>= 0)"><Real unit="1" start="0.1" min="0"/></ScalarVariable>
    <!-- 8 --> <ScalarVariable name="F" valueReference="7" causality="input" variability="continuous"
                description="Force per unit mass"><Real unit="m/s2" start="0"/></ScalarVariable>
    <!-- 9 --> <ScalarVariable name="energy" valueReference="8" causality="output" variability="continuous"
                initial="calculated" description="0.5 v^2 + 0.5 omega^2 x^2"><Real unit="m2/s2"/></ScalarVariable>
    <!-- 10 --> <ScalarVariable name="crossings" valueReference="0" causality="output" variability="discrete"
                initial="calculated" description="Zero crossings of x since the initialization"><Integer/></ScalarVariable>
    <!-- 11 --> <ScalarVariable name="positive" valueReference="0" causality="output" variability="discrete"
                initial="calculated" description="x is above zero (the side of the last crossing)"><Boolean/></ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies=""/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="9" dependencies="2 4"/>
      <Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies=""/>
    </Outputs>
    <Derivatives>
      <Unknown index="3" dependencies="4"/>
      <Unknown index="5" dependencies="2 4 8"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="3"/>
      <Unknown index="5"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
