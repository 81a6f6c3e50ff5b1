$schema: "https://json-schema.org/draft/2020-12/schema"
description: sphstudy study configuration (config.yaml)
type: object
additionalProperties: false
required: [results, sweep, scenes, dt_mode, threads, poisson_solver, params, resources]
$defs:
  scene_name:
    enum: [couette, cavity, poiseuille]
  method_name:
    enum: [wcsph, isph]
  scene_times:
    type: object
    additionalProperties: false
    required: [t_end, t_out]
    properties:
      t_end: {type: number, exclusiveMinimum: 0}
      t_out:
        type: array
        minItems: 1
        items: {type: number, minimum: 0}
  param_set:
    type: object
    additionalProperties: {type: [number, string, boolean]}
  grid_point:
    type: object
    additionalProperties:
      anyOf:
        - {type: [number, string, boolean]}
        - {type: array, minItems: 1, items: {type: [number, string, boolean]}}
  campaign:
    type: object
    additionalProperties: false
    required: [grids]
    properties:
      base: {$ref: "#/$defs/grid_point"}
      grids:
        type: array
        minItems: 1
        items: {$ref: "#/$defs/grid_point"}
properties:
  results: {type: string, minLength: 1}
  sweep:
    type: object
    additionalProperties: false
    required: [scenes, methods, n]
    properties:
      scenes:
        type: array
        minItems: 1
        uniqueItems: true
        items: {$ref: "#/$defs/scene_name"}
      methods:
        type: array
        minItems: 1
        uniqueItems: true
        items: {$ref: "#/$defs/method_name"}
      n:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: integer, minimum: 16}
  scenes:
    type: object
    additionalProperties: false
    properties:
      couette: {$ref: "#/$defs/scene_times"}
      cavity: {$ref: "#/$defs/scene_times"}
      poiseuille: {$ref: "#/$defs/scene_times"}
  dt_mode:
    enum: [paper, cfl]
  dt:
    anyOf:
      - type: "null"
      - {type: number, exclusiveMinimum: 0}
  threads: {type: integer, minimum: 1}
  poisson_solver:
    enum: [spectral, sor]
  params:
    type: object
    additionalProperties: false
    properties:
      all: {$ref: "#/$defs/param_set"}
      wcsph: {$ref: "#/$defs/param_set"}
      isph: {$ref: "#/$defs/param_set"}
  variants:
    type: object
    propertyNames: {pattern: "^[A-Za-z0-9_]+$"}
    additionalProperties:
      anyOf:
        - type: "null"
        - {$ref: "#/$defs/param_set"}
  campaigns:
    type: object
    additionalProperties: false
    properties:
      stability: {$ref: "#/$defs/campaign"}
      time_vs_error: {$ref: "#/$defs/campaign"}
      variants: {$ref: "#/$defs/campaign"}
      convergence: {$ref: "#/$defs/campaign"}
      poiseuille: {$ref: "#/$defs/campaign"}
      gauge: {$ref: "#/$defs/campaign"}
      hdx: {$ref: "#/$defs/campaign"}
      sound: {$ref: "#/$defs/campaign"}
      walls: {$ref: "#/$defs/campaign"}
      solvers: {$ref: "#/$defs/campaign"}
      ensemble: {$ref: "#/$defs/campaign"}
      steady: {$ref: "#/$defs/campaign"}
      flow: {$ref: "#/$defs/campaign"}
  reference:                # the finite-difference cavity reference (sphstudy reference)
    type: object
    additionalProperties: false
    required: [cells]
    properties:
      cells: {type: integer}   # its range: fdcavity.check_cells
  resources:
    type: object
    additionalProperties: false
    required: [runtime_min, mem_mb]   # the rules read both
    properties:
      runtime_min: {type: integer, minimum: 1}
      mem_mb: {type: integer, minimum: 1}
