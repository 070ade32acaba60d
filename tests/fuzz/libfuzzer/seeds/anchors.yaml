a: &a [1, 2]
b: [*a, *a]
c: {d: "\u00e9", e: !!str 1, f: 1e999, g: .nan}
