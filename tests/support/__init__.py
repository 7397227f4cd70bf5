"""What the tests share, in one place: scenes built in code (:mod:`.scenes`),
the catalogue of shapes at random poses (:mod:`.catalogue`, each kind's own
``example``, the stress matrix's shapes too), the comparison of a GL frame
with the float64 twin (:mod:`.frames`), the command line (:mod:`.cli`) and
the tolerances the tests hold the renderer to, each named with where its
value comes from (:mod:`.tolerances`). Test modules import from here, never
from each other."""
