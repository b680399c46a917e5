"""3×3 products on matrices given as three rows of plain floats (a fourth column, as in
``RigidTransform.GetAsMatrix34().tolist()``, is ignored).

The float fast paths of the sensors and the COM IK use these instead of numpy: on 3×3 and with
the cold caches of the closed loop, an unrolled product costs about half a numpy matmul.
"""


def Transpose(a):
    """aᵀ, as rows."""
    return tuple(zip(a[0][:3], a[1][:3], a[2][:3]))


def Mul(a, b):
    """The product a b, as rows."""
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = a[0][:3], a[1][:3], a[2][:3]
    (b00, b01, b02), (b10, b11, b12), (b20, b21, b22) = b[0][:3], b[1][:3], b[2][:3]
    return ((a00 * b00 + a01 * b10 + a02 * b20, a00 * b01 + a01 * b11 + a02 * b21,
             a00 * b02 + a01 * b12 + a02 * b22),
            (a10 * b00 + a11 * b10 + a12 * b20, a10 * b01 + a11 * b11 + a12 * b21,
             a10 * b02 + a11 * b12 + a12 * b22),
            (a20 * b00 + a21 * b10 + a22 * b20, a20 * b01 + a21 * b11 + a22 * b21,
             a20 * b02 + a21 * b12 + a22 * b22))


def TMul(a, b):
    """The product aᵀ b, as rows."""
    return Mul(Transpose(a), b)


def MulT(a, b):
    """The product a bᵀ, as rows."""
    return Mul(a, Transpose(b))


def MulVec(a, v):
    """The product a v, as a list."""
    x, y, z = v
    return [a[0][0] * x + a[0][1] * y + a[0][2] * z, a[1][0] * x + a[1][1] * y + a[1][2] * z,
            a[2][0] * x + a[2][1] * y + a[2][2] * z]


def TMulVec(a, v):
    """The product aᵀ v, as a list."""
    return MulVec(Transpose(a), v)
