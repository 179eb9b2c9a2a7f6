<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="pd_controller"
  guid="{6a1f3c52-8d0e-4b7a-9e21-5c3d7f0a4b18}"
  description="PD depth controller in C: 8 lbf/ft, 12 lbf s/ft, bias cancelled, thrust map inverted"
  generationTool="hand-written" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="pd_controller" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true" canSerializeFMUstate="true"/>
  <UnitDefinitions>
    <Unit name="ft"><BaseUnit m="1" factor="0.3048"/></Unit>
    <Unit name="ft/s"><BaseUnit m="1" s="-1" factor="0.3048"/></Unit>
    <Unit name="lbf"><BaseUnit kg="1" m="1" s="-2" factor="4.4482216152605"/></Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0.0" stepSize="0.2"/>
  <ModelVariables>
    <!-- 1 --><ScalarVariable name="state_estimate" valueReference="0" causality="input"
      variability="discrete" description="Filtered depth at sample N, positive down">
      <Real unit="ft" start="0"/></ScalarVariable>
    <!-- 2 --><ScalarVariable name="rate_estimate" valueReference="1" causality="input"
      variability="discrete" description="Filtered depth rate at sample N, positive down">
      <Real unit="ft/s" start="0"/></ScalarVariable>
    <!-- 3 --><ScalarVariable name="desired" valueReference="2" causality="input"
      variability="discrete" description="Reference-model depth at N">
      <Real unit="ft" start="0"/></ScalarVariable>
    <!-- 4 --><ScalarVariable name="desired_rate" valueReference="3" causality="input"
      variability="discrete" description="Reference-model depth rate at N">
      <Real unit="ft/s" start="0"/></ScalarVariable>
    <!-- 5 --><ScalarVariable name="c" valueReference="4" causality="input"
      variability="discrete" description="Estimated thrust bias">
      <Real unit="lbf" start="0"/></ScalarVariable>
    <!-- 6 --><ScalarVariable name="forward_setpoint_error" valueReference="5" causality="input"
      variability="discrete" description="Thruster's forward set-point error e_f">
      <Real unit="lbf" start="0"/></ScalarVariable>
    <!-- 7 --><ScalarVariable name="reverse_setpoint_error" valueReference="6" causality="input"
      variability="discrete" description="Thruster's reverse set-point error e_r">
      <Real unit="lbf" start="0"/></ScalarVariable>
    <!-- 8 --><ScalarVariable name="safety_net_active" valueReference="7" causality="input"
      variability="discrete" description="The estimator's safety net is engaged">
      <Boolean start="false"/></ScalarVariable>
    <!-- 9 --><ScalarVariable name="control" valueReference="8" causality="output"
      variability="discrete" initial="exact" description="Vertical thrust command T_v, positive down">
      <Real unit="lbf" start="0"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="9" dependencies=""/></Outputs>
  </ModelStructure>
</fmiModelDescription>
