#!/usr/bin/python3
# Writes the seed corpora tests/fuzz/corpus/<harness>/: small valid inputs,
# one per feature worth starting from. Deterministic (gzip mtime 0), so a
# re-run gives the same bytes; the files are committed, this is how they
# were made. Usage: tests/fuzz/make_corpus.py
import gzip
import os
import shutil
import struct

here = os.path.dirname(os.path.abspath(__file__))
root = os.path.dirname(os.path.dirname(here))
corpus = os.path.join(here, "corpus")


def put(harness, name, data):
    d = os.path.join(corpus, harness)
    os.makedirs(d, exist_ok=True)
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)


def gz(data):
    return gzip.compress(data, mtime=0)


# ---------------------------------------------------------------- NIfTI

DT = {"uint8": (2, 8, "B"), "int8": (256, 8, "b"), "uint16": (512, 16, "H"), "int16": (4, 16, "h"),
      "uint32": (768, 32, "I"), "int32": (8, 32, "i"), "float32": (16, 32, "f"), "float64": (64, 64, "d")}


def nifti1(dims, dtype, values, spacing=(1, 1, 1), slope=0.0, inter=0.0, big=False, ext=b"", ndim=None):
    e = ">" if big else "<"
    code, bitpix, fmt = DT[dtype]
    dim = [ndim or len(dims)] + list(dims) + [1] * (7 - len(dims))
    voxoff = 352 + len(ext)
    h = bytearray(348)
    struct.pack_into(e + "i", h, 0, 348)
    struct.pack_into(e + "8h", h, 40, *dim)
    struct.pack_into(e + "hh", h, 70, code, bitpix)
    struct.pack_into(e + "8f", h, 76, 1.0, *spacing, 1, 1, 1, 1)
    struct.pack_into(e + "fff", h, 108, voxoff, slope, inter)
    struct.pack_into(e + "B", h, 123, 2)  # xyzt_units: mm
    h[344:348] = b"n+1\0"
    flag = bytes([1, 0, 0, 0]) if ext else bytes(4)
    return bytes(h) + flag + ext + struct.pack(e + str(len(values)) + fmt, *values)


def nifti2(dims, dtype, values, spacing=(1, 1, 1), big=False):
    e = ">" if big else "<"
    code, bitpix, fmt = DT[dtype]
    dim = [len(dims)] + list(dims) + [1] * (7 - len(dims))
    h = bytearray(540)
    struct.pack_into(e + "i", h, 0, 540)
    h[4:12] = b"n+2\0\r\n\x1a\n"
    struct.pack_into(e + "hh", h, 12, code, bitpix)
    struct.pack_into(e + "8q", h, 16, *dim)
    struct.pack_into(e + "8d", h, 104, 1.0, *spacing, 1, 1, 1, 1)
    struct.pack_into(e + "q", h, 168, 544)
    struct.pack_into(e + "i", h, 500, 2)
    return bytes(h) + bytes(4) + struct.pack(e + str(len(values)) + fmt, *values)


def nifti_ext(code, payload):  # esize is a multiple of 16, including its 8 bytes
    size = (8 + len(payload) + 15) // 16 * 16
    return struct.pack("<ii", size, code) + payload + bytes(size - 8 - len(payload))


def seeds_nifti():
    put("fuzz_nifti", "u8_4x4x4.nii", nifti1((4, 4, 4), "uint8", [i * 4 % 256 for i in range(64)]))
    put("fuzz_nifti", "i16_be_scaled.nii",
        nifti1((3, 3, 3), "int16", [i * 100 - 1024 for i in range(27)], (0.5, 0.5, 2.0), 2.0, -10.0, big=True))
    put("fuzz_nifti", "f32_2x3x4.nii", nifti1((2, 3, 4), "float32", [i / 7 for i in range(24)]))
    put("fuzz_nifti", "f64_ext.nii",
        nifti1((2, 2, 2), "float64", [0.5 * i for i in range(8)], ext=nifti_ext(4, b"<xml>vpsim</xml>")))
    put("fuzz_nifti", "i32_4d_t1.nii", nifti1((2, 2, 3, 1), "int32", list(range(-6, 6)), ndim=4))
    put("fuzz_nifti", "u32.nii", nifti1((2, 2, 2), "uint32", [i * 1000003 for i in range(8)]))
    put("fuzz_nifti", "i8.nii", nifti1((2, 2, 2), "int8", [-128, -1, 0, 1, 2, 3, 64, 127]))
    put("fuzz_nifti", "u16_nifti2.nii", nifti2((3, 2, 2), "uint16", [i * 5000 for i in range(12)], (1, 2, 3)))
    put("fuzz_nifti", "f32_nifti2_be.nii", nifti2((2, 2, 2), "float32", [1.5, -2, 3, 4, 5, 6, 7, 8], big=True))
    put("fuzz_nifti", "u8_gz.nii.gz", gz(nifti1((4, 4, 2), "uint8", list(range(0, 256, 8)))))


# ---------------------------------------------------------------- NRRD


def seeds_nrrd():
    put("fuzz_nrrd", "uchar_raw.nrrd",
        "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 4 4\nspacings: 1 1 2.5\nencoding: raw\n\n".encode()
        + bytes(i * 4 % 256 for i in range(64)))
    put("fuzz_nrrd", "short_ascii_space.nrrd",
        "NRRD0005\n# a comment\ntype: short\ndimension: 3\nspace: left-posterior-superior\nsizes: 2 2 2\n"
        "space directions: (0.5,0,0) (0,0.5,0) (0,0,1.5)\nkinds: domain domain domain\n"
        "space origin: (0,0,0)\nendian: little\nencoding: ascii\n\n-1024 -1 0 1 2 100 1000 3071\n")
    put("fuzz_nrrd", "float_gzip.nrrd",
        "NRRD0004\ntype: float\ndimension: 3\nsizes: 3 3 3\nendian: little\nencoding: gzip\n\n".encode()
        + gz(struct.pack("<27f", *[i / 3 for i in range(27)])))
    put("fuzz_nrrd", "ushort_hex_be.nrrd",
        "NRRD0004\ntype: unsigned short\ndimension: 3\nsizes: 2 2 2\nendian: big\nencoding: hex\n\n"
        + struct.pack(">8H", *[i * 9000 for i in range(8)]).hex() + "\n")
    put("fuzz_nrrd", "int_keyvalue.nrrd",
        "NRRD0004\ntype: int\ndimension: 3\nsizes: 2 3 2\ncenters: cell cell cell\nlabels: \"x\" \"y\" \"z\"\n"
        "units: \"mm\" \"mm\" \"mm\"\nvpsim:=fuzz seed\nendian: little\nencoding: raw\n\n".encode()
        + struct.pack("<12i", *range(-6, 6)))
    put("fuzz_nrrd", "detached_uchar.nhdr",
        "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nencoding: raw\ndata file: in.raw\n\n".encode()
        + bytes(range(0, 256, 32)))
    put("fuzz_nrrd", "detached_double_be_skip.nhdr",
        "NRRD0004\ntype: double\ndimension: 3\nsizes: 2 2 2\nspacings: 1 2 3\nendian: big\nencoding: raw\n"
        "line skip: 1\nbyte skip: 4\ndata file: ./in.raw\n\n".encode()
        + b"skip this line\nABCD" + struct.pack(">8d", *[i * 0.25 for i in range(8)]))
    put("fuzz_nrrd", "detached_gzip_short.nhdr",
        "NRRD0004\ntype: short\ndimension: 3\nsizes: 3 2 2\nendian: little\nencoding: gz\n"
        "data file: in.raw\n\n".encode() + gz(struct.pack("<12h", *range(-600, 600, 100))))


# ---------------------------------------------------------------- raw


def seeds_raw():
    # Name convention: W, H, D, type index (harness.h kTypes), then the data.
    put("fuzz_raw", "name_u8_4x4x4", bytes([4, 4, 4, 0]) + bytes(i * 4 % 256 for i in range(64)))
    put("fuzz_raw", "name_u16_2x3x4", bytes([2, 3, 4, 2]) + struct.pack("<24H", *[i * 2000 for i in range(24)]))
    put("fuzz_raw", "name_f32_3x3x3", bytes([3, 3, 3, 6]) + struct.pack("<27f", *[i / 5 for i in range(27)]))
    put("fuzz_raw", "name_i16_2x2x2", bytes([2, 2, 2, 3]) + struct.pack("<8h", -5, -4, -3, 0, 1, 2, 3, 400))
    # Explicit layout: the query, a newline, the data.
    put("fuzz_raw", "query_u16_be", b"dims=4x4x4&type=uint16&endian=big\n" + struct.pack(">64H", *range(0, 6400, 100)))
    put("fuzz_raw", "query_f64_offset",
        b"dims=2x2x2&type=float64&offset=16&spacing=1,1,2.5&window=0,1&bits=12\n" + bytes(16)
        + struct.pack("<8d", *[i / 8 for i in range(8)]))
    put("fuzz_raw", "query_i8", b"dims=3x3x3&type=int8\n" + bytes((i * 9) % 256 for i in range(27)))
    put("fuzz_raw", "query_i32_u32", b"dims=2x2x3&type=int32&endian=little\n" + struct.pack("<12i", *range(-6, 6)))


# ---------------------------------------------------------------- specs


def seeds_spec():
    specs = {
        "ml": "builtin:marschner-lobb?n=16&fm=6&alpha=0.25",
        "shepp": "builtin:shepp-logan?dims=16x12x8&bits=12",
        "sphere": "builtin:sphere?n=9&value=0.5&r=0.4&cx=0.1&cy=-0.2&cz=0",
        "shell": "builtin:shell?n=8&r0=0.2&r1=0.7&spacing=1,1,2",
        "ramp": "builtin:ramp?n=8&c0=1&gx=2&gy=3&gz=4&bits=16",
        "constant": "builtin:constant?dims=4x3x2&value=7",
        "noise": "builtin:noise?n=6&seed=42&bits=12",
        "nii": "x.nii?bits=12&window=0,200",
        "nrrd": "x.nrrd?spacing=1,2,3",
        "raw_name": "v_2x2x2_uint8.raw?endian=big",
        "raw_query": "a.raw?dims=2x2x2&type=uint8&offset=0",
        "raw_query16": "a.raw?dims=2x2x2&type=int8&bits=16&window=-100,100",
    }
    for name, spec in specs.items():
        put("fuzz_volume_spec", name, spec)


# ---------------------------------------------------------------- scenes


def seeds_scene():
    for name in sorted(os.listdir(os.path.join(root, "docs", "scenes"))):
        if name.endswith(".toml"):
            shutil.copy(os.path.join(root, "docs", "scenes", name), os.path.join(corpus, "fuzz_scene", name))
    put("fuzz_scene", "empty.toml", "")
    put("fuzz_scene", "overrides",
        "[view]\nazimuth = 10\n\0view.width=64\0shading.lights.0.direction=[1,0,0]\0compositing.mode=mip"
        "\0clip.0={normal=[0,1,0], distance=2, thickness=3}")
    put("fuzz_scene", "gradient_table_crop.toml",
        "[volume]\nsource = \"x.nii.gz?bits=12\"\nwindow = [-1000, 3000]\nspacing = [1, 1, 2]\nmax_mib = 64\n\n"
        "[view]\ndirection = [-0.5, -1, -0.3]\nup = [0, 0, 1]\nwidth = 64\nheight = 48\nroll = 15\n"
        "background = [0.05, 0.05, 0.1]\n\n"
        "[classification]\norder = \"pre\"\ntable_size = 256\nopacity_correction = false\nreference_spacing = 1\n\n"
        "[classification.gradient_modulation]\nmode = \"table\"\npoints = [[0, 0], [0.01, 0.5], [0.05, 1]]\n"
        "opacity = true\ndiffuse = true\nspecular = false\n\n"
        "[shading]\nambient = 0.25\nexponent = 30\n\n[[shading.lights]]\ndirection = [0, 0, 1]\n\n"
        "[[shading.lights]]\ndirection = [-0.5, 0.7, 0.5]\ncolor = [0.4, 0.4, 0.5]\n\n"
        "[compositing]\nmode = \"lmip\"\nlmip_threshold = 0.3\n\n"
        "[sampling]\nsupersampling = 4\ninterpolation = \"trilinear\"\ngradient = \"voxel-interpolated\"\n\n"
        "[crop]\nenabled = true\npreset = \"inverted-cross\"\nx = [10, 20]\ny = [5, 25]\nz = [0, 3]\n\n"
        "[[clip]]\nnormal = [1, 1, 0]\ndistance = -3\nthickness = 4\nfalloff = 0.5\nkeep = \"inside\"\n")
    put("fuzz_scene", "table_file_step.toml",
        "[classification]\ntable_file = \"tf.txt\"\npreintegration_size = 64\n"
        "[classification.gradient_modulation]\nmode = \"step\"\nthreshold = 0.02\n"
        "[crop]\nmask = 0x1234567\n[sampling]\ninterpolation = \"nearest\"\n"
        "[compositing]\nmode = \"minip\"\n")
    put("fuzz_scene", "inline_tables",
        "volume = { source = 'builtin:sphere?n=32', bits = 8 }\nview.azimuth = -45.5e0\n"
        "shading = { enabled = true, lights = [ { direction = [1, 2, 3], color = [1, 0.5, 0] } ] }\n"
        "\0volume.source=builtin:noise?n=8\0view.zoom=2\0crop.enabled=true\0view.background=[0,0,0.2]")


# ---------------------------------------------------------------- hardware configs


def seeds_hw_config():
    shutil.copy(os.path.join(root, "hwmodel", "presets", "vp500.toml"),
                os.path.join(corpus, "fuzz_hw_config", "vp500.toml"))
    put("fuzz_hw_config", "empty.toml", "")
    # Every key, as hw_config_to_toml writes it (the defaults, linear layout).
    put("fuzz_hw_config", "resolved_linear.toml",
        "pipelines = 4\nslice_slots = 0\nlink_fifo_depth = 4\ninterpolation_latency = 2\ngradient_latency = 2\n"
        "shading_latency = 4\ncompositing_latency = 2\nwatchdog_cycles = 200000\nstall_rate = 0.0\nseed = 1\n\n"
        "[memory]\nlayout = \"linear\"\nmodules = 4\nbanks = 4\nrow_bytes = 1024\nbus_bits = 16\nburst_length = 8\n"
        "word_bits = 16\nmodule_mbytes = 32\nddr = false\nt_rcd = 3\nt_cl = 3\nt_rp = 3\nt_ras = 6\nt_rc = 9\n"
        "t_rrd = 2\nt_ccd = 1\nt_rfc = 9\nt_refi = 1039\nmem_clock_mhz = 133.0\npipeline_clock_mhz = 125.0\n"
        "request_fifo_depth = 4\nqueue_depth = 4\nreturn_depth = 4\nresponse_fifo_depth = 16\nideal = false\n")
    # Blocked layout, 8-bit words on an 8-bit DDR bus, 16 pipelines, stalls.
    put("fuzz_hw_config", "blocked_ddr8.toml",
        "pipelines = 16\nslice_slots = 6\nlink_fifo_depth = 2\nstall_rate = 0.25\nseed = 7\n"
        "[memory]\nlayout = 'blocked'\nword_bits = 8\nbus_bits = 8\nburst_length = 8\nddr = true\n"
        "modules = 2\nbanks = 8\nrow_bytes = 512\nmem_clock_mhz = 266.0\nqueue_depth = 16\n")
    # Ideal memory, one pipeline, inline table, no refresh.
    put("fuzz_hw_config", "ideal_inline",
        "pipelines = 1\nmemory = { layout = \"skewed\", ideal = true, t_refi = 0 }\n")
    # The preset's text plus overrides (NUL-separated, as -H gives them).
    put("fuzz_hw_config", "overrides",
        "pipelines = 2\n[memory]\nlayout = \"skewed\"\n"
        "\0memory.layout=linear\0memory.t_cl=4\0stall_rate=0.1\0memory.mem_clock_mhz=100")
    put("fuzz_hw_config", "overrides_wide_bus",
        "\0memory.bus_bits=64\0memory.burst_length=2\0memory.ddr=true\0memory.modules=8")
    # Number formats: a table each, and overrides of a format's three keys.
    put("fuzz_hw_config", "formats.toml",
        "pipelines = 2\n[formats.sample]\nformat = \"uq12.4\"\nrounding = \"truncate\"\n"
        "[formats.accumulator_alpha]\nformat = \"unorm9\"\nsaturate = false\n"
        "[formats.pixel]\nformat = \"unorm8\"\n[formats.gradient]\nformat = \"sq11.3\"\n")
    put("fuzz_hw_config", "overrides_formats",
        "\0formats.weight.format=\"uq0.6\"\0formats.table_rgb.format=\"unorm5\"\0formats.table_alpha.rounding=\"truncate\""
        "\0formats.accumulator_rgb = {format = \"uq1.9\", saturate = false}")
    put("fuzz_hw_config", "overrides_timing",
        "watchdog_cycles = 1000\n"
        "\0memory.t_rc=12\0memory.t_ras = 8\0 memory.t_refi=200\0memory = {t_rfc = 20, return_depth = 1}")


# ---------------------------------------------------------------- fps comparison sets


def seeds_fps_set():
    shutil.copy(os.path.join(root, "hwmodel", "presets", "fps", "default.toml"),
                os.path.join(corpus, "fuzz_fps_set", "default.toml"))
    # Every key once, relative files, a published figure by samples/s only.
    put("fuzz_fps_set", "small.toml",
        'volume = "builtin:sphere?n=8"\n'
        'entries = [{ name = "a", hw = "vp500", hw_overrides = ["pipelines=2"], scene = ["view.width=8"] },\n'
        '           { name = "b.x", hw = "presets/b.toml", volume = "v.nii", note = "n" }]\n'
        '[[published]]\nentry = "a"\ndims = [8, 8, 8]\nsamples_per_s = 1e6\ntag = "R/I"\nsource = "s"\n')


# ---------------------------------------------------------------- sweep files


def seeds_sweep():
    shutil.copy(os.path.join(root, "docs", "sweeps", "smoke.toml"), os.path.join(corpus, "fuzz_sweep", "smoke.toml"))
    shutil.copy(os.path.join(root, "tests", "sweep", "shards.toml"), os.path.join(corpus, "fuzz_sweep", "shards.toml"))
    # Every key once: ranges up and down, a zipped group, a refused point.
    put("fuzz_sweep", "ranges.toml",
        'description = "d"\nhw = "vp500"\nvolume = "builtin:sphere?n=8"\n'
        'scene_overrides = ["view.width=8"]\nhw_overrides = ["link_fifo_depth=8"]\n'
        '[[axis]]\nhw = "pipelines"\nvalues = [2, 3]\n'
        '[[axis]]\nscene = "view.azimuth"\nfrom = 90.0\nto = 0\nstep = -45\n'
        '[[axis]]\n[[axis.zip]]\nhw = "memory.modules"\nfrom = 2\nto = 4\nstep = 2\n'
        '[[axis.zip]]\nscene = "view.direction"\nvalues = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]\n')


if __name__ == "__main__":
    if os.path.isdir(corpus):
        shutil.rmtree(corpus)
    os.makedirs(os.path.join(corpus, "fuzz_scene"))
    os.makedirs(os.path.join(corpus, "fuzz_hw_config"))
    os.makedirs(os.path.join(corpus, "fuzz_fps_set"))
    os.makedirs(os.path.join(corpus, "fuzz_sweep"))
    seeds_nifti()
    seeds_nrrd()
    seeds_raw()
    seeds_spec()
    seeds_scene()
    seeds_hw_config()
    seeds_fps_set()
    seeds_sweep()
