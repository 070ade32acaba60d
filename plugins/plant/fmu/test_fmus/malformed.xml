<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="broken" guid="{0}">
  <ModelExchange modelIdentifier="broken">
  <ModelVariables>
</fmiModelDescription>
