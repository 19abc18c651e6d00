from bgtui.launch import main

if __name__ == "__main__":       # a worker process importing this module must not run bgtui
    raise SystemExit(main())
