- all:
  - object: $alt
    relation: skiros:contain
    subject: :compartment_a
  some:
    alt: kit:Alternator
- all:
  - object: $comp
    relation: skiros:contain
    subject: :compartment_b
  some:
    comp: kit:Compressor
